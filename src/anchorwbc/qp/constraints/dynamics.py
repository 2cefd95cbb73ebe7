"""Eq. (17): the rigid-body dynamics  M v̇ + C v + τ_g + D v = S^T τ + Σ J_cj^T f_cj.

The joints' known viscous friction D v of the nominal model is kept on the left-hand side.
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
        return layout.nv

    def fill(self, ctx: QPContext, rows: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> None:
        lay, model = ctx.layout, ctx.model
        rows[:, lay.qdd] = model.M
        rows[6:, lay.tau] = -np.eye(lay.nu)
        for side in lay.stance:
            rows[:, lay.foot_forces(side)] = -ctx.contact_jacobian_t(side)
        lo[:] = -(model.bias + model.damping)
        hi[:] = lo
