"""Per-trial metrics of a closed-loop run, named as the ``trials`` table's columns."""

from __future__ import annotations

import numpy as np

from anchorwbc.controllers import Controller
from anchorwbc.recorder import max_ignoring_nan
from anchorwbc.simulation import RunResult


def run_metrics(result: RunResult, controller: Controller, wall_time_s: float) -> dict:
    """success is set by the scenario; this fills the measured columns.

    ``max_output_error_m`` and ``epsilon_estimate_m`` come from the controller's own
    summary of the run (for the proposed controller: eq. (12) with ‖OT‖∞ the maximum of OT
    over this run, Remark 4, and the tight output bound β_e, see
    :func:`anchorwbc.certificates.run_figures`); None for controllers without them."""
    a = result.recorder.arrays()
    dt = controller.control_dt
    own = controller.summary(a)
    return {
        "failure_reason": result.fall_reason,
        "fall_time_s": result.fall_time,
        "energy_tau2": float(np.sum(a["tau_sq"]) * dt * result.recorder.stride),
        "max_com_error_m": max_ignoring_nan(a["com_error"]),
        "max_output_error_m": own.get("max_output_error_m"),
        "solve_time_median_us": float(np.median(a["solve_time_us"])),
        "solve_time_max_us": float(np.max(a["solve_time_us"])),
        "wall_time_s": float(wall_time_s),
        "qp_failures": int(result.qp_failures),
        "simulated_s": float(a["t"][-1] + dt) if len(a["t"]) else 0.0,
        "epsilon_estimate_m": own.get("epsilon_estimate_m"),
    }
