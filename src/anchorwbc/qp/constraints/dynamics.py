"""Eq. (17): the rigid-body dynamics  M v̇ + C v + τ_g + D v = S^T τ + Σ J_cj^T f_cj.

The joints' known viscous friction D v of the nominal model is kept on the left-hand side.
When τ is not a decision variable (it is eliminated through the actuated rows, see
:meth:`~anchorwbc.qp.context.QPContext.tau_affine`) only the 6 unactuated (floating-base)
rows remain: the Newton-Euler equations of the whole robot.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from anchorwbc.qp.context import QPContext
from anchorwbc.qp.layout import VariableLayout


@dataclass
class DynamicsConstraint:
    name: str = "dynamics (17)"
    equality: bool = True

    def num_rows(self, layout: VariableLayout) -> int:
        return layout.nv if layout.with_tau else layout.nv - layout.nu

    def fill(self, ctx: QPContext, rows: np.ndarray, lo: np.ndarray, hi: np.ndarray,
             first: bool = False) -> None:
        lay = ctx.layout
        k = rows.shape[0]
        ctx.write_dynamics_rows(rows, slice(0, k))
        if lay.with_tau and first:
            rows[6:, lay.tau] = -np.eye(lay.nu)
        np.negative(ctx.passive[:k], out=lo)
        hi[:] = lo
