"""Per-trial metrics of a closed-loop run, named as the ``trials`` table's columns."""

from __future__ import annotations

import numpy as np

from anchorwbc.audit import certificate_audit, run_epsilon
from anchorwbc.recorder import max_ignoring_nan


def run_metrics(result, controller, wall_time_s: float,
                theorem1_assumptions: bool = False) -> dict:
    """success is set by the scenario; this fills the measured columns.

    ``epsilon_estimate_m`` is eq. (12) with ‖OT‖∞ the maximum of OT over this run (Remark 4)
    and the tight output bound β_e (see :mod:`anchorwbc.certificates`); None for controllers
    without a storage function.  The certificate audit (:mod:`anchorwbc.audit`) is added;
    ``theorem1_assumptions`` says whether the scenario meets Theorem 1's assumptions."""
    a = result.recorder.arrays()
    dt = controller.control_dt
    metrics = {
        "failure_reason": result.fall_reason,
        "fall_time_s": result.fall_time,
        "energy_tau2": float(np.sum(a["tau_sq"]) * dt),
        "max_com_error_m": max_ignoring_nan(a["com_error"]),
        "max_output_error_m": max_ignoring_nan(a["output_error"]),
        "solve_time_median_us": float(np.median(a["solve_time_us"])),
        "solve_time_max_us": float(np.max(a["solve_time_us"])),
        "wall_time_s": float(wall_time_s),
        "qp_failures": int(result.qp_failures),
        "simulated_s": float(a["t"][-1] + dt) if len(a["t"]) else 0.0,
        "epsilon_estimate_m": None,
    }
    metrics["epsilon_estimate_m"] = run_epsilon(controller, a)
    metrics.update(certificate_audit(a, dt, metrics["epsilon_estimate_m"],
                                     theorem1_assumptions))
    return metrics
