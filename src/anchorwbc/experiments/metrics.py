"""Per-trial metrics of a closed-loop run, named as the ``trials`` table's columns."""

from __future__ import annotations

import numpy as np

from anchorwbc import certificates as cert
from anchorwbc.recorder import max_ignoring_nan


def run_metrics(result, controller, wall_time_s: float) -> dict:
    """success is set by the scenario; this fills the measured columns.

    ``epsilon_estimate_m`` is eq. (12) with ‖OT‖∞ the maximum of OT over this run (Remark 4)
    and the tight output bound β_e (see :mod:`anchorwbc.certificates`); None for controllers
    without a storage function."""
    a = result.recorder.arrays()
    dt = controller.control_dt
    metrics = {
        "failure_reason": result.fall_reason,
        "fall_time_s": result.fall_time,
        "energy_tau2": float(np.sum(a["tau_sq"]) * dt * result.recorder.stride),
        "max_com_error_m": max_ignoring_nan(a["com_error"]),
        "max_output_error_m": max_ignoring_nan(a["output_error"]),
        "solve_time_median_us": float(np.median(a["solve_time_us"])),
        "solve_time_max_us": float(np.max(a["solve_time_us"])),
        "wall_time_s": float(wall_time_s),
        "qp_failures": int(result.qp_failures),
        "simulated_s": float(a["t"][-1] + dt) if len(a["t"]) else 0.0,
        "epsilon_estimate_m": None,
    }
    ot = max_ignoring_nan(a["ot"])
    alpha = getattr(controller, "alpha", 0.0)
    if ot is not None and alpha > 0:
        kappa = controller.config.kappa
        b_e = cert.beta_schur(kappa, alpha, controller.model.mass)
        metrics["epsilon_estimate_m"] = cert.precision(ot, alpha, kappa, b_e)
    return metrics
