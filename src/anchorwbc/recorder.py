"""Per-control-step log of a run, written as a NumPy ``.npz`` file.

Columns (one row per control step; SI units):

==================  =======  ==========================================================
``t``               (N,)     time [s]
``y1``              (N, 3)   true CoM of the world's robot [m] (eq. 6)
``y1_est``          (N, 3)   CoM of the controller's model at the estimated state [m]
``y2``              (N, 3)   CoM-model state x2 (eq. 3) before the step's update [m]
``y3``              (N, 3)   LIP template CoM p_lip (eq. 2) [m]
``u2``              (N, 3)   optimised CoM-model input [m/s]
``u2_des``          (N, 3)   interface (4) input [m/s]
``V``               (N,)     storage function (9) [m²]
``H``               (N,)     Hamiltonian (10) [J]
``output_error``    (N,)     ‖y1 − y2‖ (controller's estimate) [m]
``com_error``       (N,)     ‖y1 − y3‖ (true CoM) [m]
``tau``             (N, nu)  joint torques sent to the world [N m]
``tau_sq``          (N,)     τᵀτ [N² m²]
``push``            (N, 3)   external push force acting on the robot [N]
``p_null``          (N,)     vᵀ(u1 − u_V) = vᵀNᵀτ0, null-space power [W]
``p_int``           (N,)     vᵀNᵀτ0 − vᵀK_D v, net internal power [W]
``supply``          (N,)     (J K_D v − 2κe)ᵀu2 [W], supply rate of (13)
``ot``              (N,)     "other terms" of Theorem 1's proof (τ_ext = 0)
``passivity_slack`` (N,)     slack s ≥ 0 of the passivity row p_int ≤ s [W] (``passive``
                             controller; NaN for the others and on failed solves)
``solve_time_us``   (N,)     QP solve time [µs]
``qp_ok``           (N,)     1 where the QP solved, 0 where the fallback acted
``pelvis``          (N, 3)   true pelvis position [m]
``left_sole``       (N, 3)   true left sole-frame position [m] (``right_sole`` likewise)
``left_stance``     (N,)     1 where the controller treats the left foot as a contact
``left_contacts``   (N,)     number of contact points of the left sole (``right_…``)
``left_normal``     (N,)     summed normal force on the left sole [N] (``right_…``)
``left_tilt``       (N,)     angle of the left sole's normal to the vertical [rad]
==================  =======  ==========================================================

Scalars of the run (α, its bounds, β, …) are stored in the file under ``meta_*`` keys.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np


class Recorder:
    """Accumulates rows of named values; arrays are stacked on :meth:`arrays`."""

    def __init__(self) -> None:
        self._cols: dict[str, list] = defaultdict(list)
        self.meta: dict[str, float | str] = {}

    def append(self, **values) -> None:
        for key, value in values.items():
            self._cols[key].append(np.copy(value))

    def __len__(self) -> int:
        return len(self._cols["t"]) if "t" in self._cols else 0

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(v) for k, v in self._cols.items()}

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        meta = {f"meta_{k}": np.asarray(v) for k, v in self.meta.items()}
        np.savez_compressed(path, **self.arrays(), **meta)
        return path


def max_ignoring_nan(x: np.ndarray) -> float | None:
    """Largest entry ignoring NaN (columns a controller does not log are NaN); None when
    there is no finite entry at all."""
    x = np.asarray(x, dtype=float)
    return float(np.nanmax(x)) if x.size and np.any(np.isfinite(x)) else None


def load_log(path: str | Path) -> tuple[dict[str, np.ndarray], dict[str, object]]:
    """Read a log written by :meth:`Recorder.save`: (columns, meta)."""
    with np.load(path) as data:
        cols = {k: data[k] for k in data.files if not k.startswith("meta_")}
        meta = {k[5:]: data[k].item() for k in data.files if k.startswith("meta_")}
    return cols, meta
