"""Eq. (18): the whole-body input follows the energy-shaping interface up to null-space terms,

    u_V(x1, x2, u2) + N^T τ0 = S^T τ + Σ J_cj^T f_cj,                       (18)

with N^T = I − J^T J̄^T the dynamically consistent null-space projector (Khatib 1987),
J̄ = M^{-1} J^T Λ and Λ = (J M^{-1} J^T)^{-1} (= m I for the CoM Jacobian).

*Reduced* form (default).  Since J̄^T N^T = 0 and N^T x = x whenever J̄^T x = 0, (18) holds
for some free τ0 if and only if

    J̄^T (S^T τ + Σ J_cj^T f_cj − u_V(u2)) = 0                                (3 rows),

and then τ0 = S^T τ + Σ J_cj^T f_cj − u_V is one valid null-space torque.  With the dynamics
(17), S^T τ + Σ J_cj^T f_cj = M v̇ + h + D v and J̄^T M = Λ J, so the rows are written in v̇:

    Λ J v̇ − J̄^T K_D J^T u2 = J̄^T (a − h − D v),   u_V = a + K_D J^T u2,

which holds whether τ is a decision variable or eliminated.  *Full* form: the
36 rows of (18) with τ0 as decision variables (the paper's statement; kept as a reference).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from anchorwbc.qp.context import QPContext
from anchorwbc.qp.layout import VariableLayout


def nullspace_projector_t(jac: np.ndarray, jbar_t: np.ndarray) -> np.ndarray:
    """N^T = I − J^T J̄^T (nv, nv)."""
    return np.eye(jac.shape[1]) - jac.T @ jbar_t


@dataclass
class InterfaceConstraint:
    full: bool = False
    name: str = "interface (18)"
    equality: bool = True

    def num_rows(self, layout: VariableLayout) -> int:
        return layout.nv if self.full else 3

    def fill(self, ctx: QPContext, rows: np.ndarray, lo: np.ndarray, hi: np.ndarray,
             first: bool = False) -> None:
        lay = ctx.layout
        a, b, jbar_t = ctx.uv_a, ctx.uv_B, ctx.jbar_t
        if self.full:
            if first:
                rows[6:, lay.tau] = np.eye(lay.nu)
            for side in lay.stance:
                rows[:, lay.foot_forces(side)] = ctx.contact_jacobian_t(side)
            rows[:, lay.u2] = -b
            rows[:, lay.tau0] = -nullspace_projector_t(ctx.model.J, jbar_t)
            lo[:] = a
        else:
            # J̄ᵀ M = Λ J M⁻¹ M = Λ J (= m J: Λ = m I for the CoM Jacobian, tested)
            rows[:, lay.qdd] = jbar_t.dot(ctx.model.M)
            rows[:, lay.u2] = -(jbar_t.dot(b) if ctx.jbar_uv_B is None else ctx.jbar_uv_B)
            np.dot(jbar_t, a - ctx.passive, out=lo)
        hi[:] = lo
