"""Eq. (21): joint torque limits  τ_min ≤ τ ≤ τ_max  [N m] (the table's efforts)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from anchorwbc.qp.context import QPContext


@dataclass
class TorqueLimits:
    scale: float = 1.0  # fraction of the table's effort limits made available to the QP
    name: str = "torque limits (21)"

    def fill_bounds(self, ctx: QPContext, lb: np.ndarray, ub: np.ndarray) -> None:
        tau_max = self.scale * ctx.model.tau_max
        lb[ctx.layout.tau] = -tau_max
        ub[ctx.layout.tau] = tau_max
