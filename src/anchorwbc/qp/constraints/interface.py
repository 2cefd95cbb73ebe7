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


@dataclass(slots=True)
class InterfaceTerms:
    """The energy-shaping interface (8) at one step, as (18) and the passivity row read it.

    u_V(u2) = ``uv_a`` + ``uv_B`` u2 with a = τ_g − 2κJᵀe − K_D v and B = K_D Jᵀ
    (:meth:`~anchorwbc.interfaces.EnergyShapingInterface.affine`); J̄ᵀ = Λ J M⁻¹ the
    dynamically consistent inverse's transpose.  Filled by the proposed controller."""

    uv_a: np.ndarray  # (nv,) a of u_V = a + B u2 [N, N m]
    uv_B: np.ndarray  # (nv, 3) B = K_D Jᵀ [N s/m]
    jbar_t: np.ndarray  # (3, nv) J̄ᵀ = Λ J M⁻¹
    kd: np.ndarray  # (nv,) diagonal of K_D of (8) [N s/m, N m s/rad]
    jbar_uv_B: np.ndarray | None = None  # (3, 3) J̄ᵀ B: the reduced (18)'s u2 block

    def jbar_t_b(self) -> np.ndarray:
        """J̄ᵀ B (3, 3), precomputed or formed."""
        return self.jbar_t.dot(self.uv_B) if self.jbar_uv_B is None else self.jbar_uv_B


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
        lay, terms = ctx.layout, ctx.interface
        a, b, jbar_t = terms.uv_a, terms.uv_B, terms.jbar_t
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
            rows[:, lay.u2] = -terms.jbar_t_b()
            np.dot(jbar_t, a - ctx.passive, out=lo)
        hi[:] = lo
