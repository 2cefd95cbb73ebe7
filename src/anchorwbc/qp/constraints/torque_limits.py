"""Eq. (21): joint torque limits  τ_min ≤ τ ≤ τ_max  [N m] (the table's efforts).

Simple bounds when τ is a decision variable; otherwise general rows on τ = T x + t0
(:meth:`~anchorwbc.qp.context.QPContext.tau_affine`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from anchorwbc.qp.context import QPContext
from anchorwbc.qp.layout import VariableLayout


@dataclass
class TorqueLimits:
    scale: float = 1.0  # fraction of the table's effort limits made available to the QP
    name: str = "torque limits (21)"
    equality: bool = False

    def num_rows(self, layout: VariableLayout) -> int:
        return 0 if layout.with_tau else layout.nu

    def fill(self, ctx: QPContext, rows: np.ndarray, lo: np.ndarray, hi: np.ndarray,
             first: bool = False) -> None:
        """Rows τ = M_a v̇ + (h + D v)_a − Σ (J_cᵀ)_a f of (17), τ_min − t0 ≤ · ≤ τ_max − t0."""
        if ctx.layout.with_tau:
            return
        _, t0 = ctx.tau_affine(out=rows)  # T written into the rows in place
        tau_max = self.scale * ctx.model.tau_max
        np.subtract(-tau_max, t0, out=lo)
        np.subtract(tau_max, t0, out=hi)

    def fill_bounds(self, ctx: QPContext, lb: np.ndarray, ub: np.ndarray) -> None:
        if ctx.layout.with_tau:
            tau_max = self.scale * ctx.model.tau_max
            lb[ctx.layout.tau] = -tau_max
            ub[ctx.layout.tau] = tau_max
