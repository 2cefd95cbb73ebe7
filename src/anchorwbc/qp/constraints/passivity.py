"""Exact passivity: one linear row making the net internal power p_int ≤ 0 at every step.

Power balance.  With U = κ‖e‖², e = y1 − y2, ė = J v − u2 and Lemma 1 (Ṁ − 2C skew), the
Hamiltonian (10) evolves as (proof of Theorem 1, before (11))

    Ḣ = vᵀ(u1 + τ_ext − τ_g) + 2κ eᵀ(J v − u2).

The QP's (18) applies u1 = u_V + Nᵀτ0 with the interface (8),
u_V = τ_g − 2κ Jᵀe − K_D (v − Jᵀu2), so

    Ḣ = (J K_D v − 2κ e)ᵀ u2 + vᵀτ_ext + p_int,    p_int = vᵀNᵀτ0 − vᵀK_D v        (11), (13)

(:mod:`anchorwbc.certificates` has the sign of the e-term).  Corollary 1,
Ḣ ≤ (J K_D v − 2κ e)ᵀu2 + vᵀτ_ext, therefore holds if and only if p_int ≤ 0; the paper's
QP (15)-(21) leaves τ0 free and does not enforce it.  This block adds

    p_int = vᵀ(u1 − u_V) − vᵀK_D v ≤ s,   s ≥ 0  (slack, penalised; see below; with a
                                                  relative margin, see "Margin").

*Reduced* form (default: τ eliminated, 3-row (18), no τ0).  The whole-body input of (7)/(18)
is u1 = Sᵀτ + Σ J_cjᵀ f_cj = M v̇ + h + D v by the dynamics (17) (h = C v + τ_g, D v the
nominal model's joint friction), and u_V = a + B u2 (a = τ_g − 2κJᵀe − K_D v, B = K_D Jᵀ,
:meth:`~anchorwbc.interfaces.EnergyShapingInterface.affine`).  With M symmetric the row
is linear in (v̇, u2, s):

    (M v)ᵀ v̇ − (Bᵀ v)ᵀ u2 − s ≤ vᵀK_D v − vᵀ(h + D v − a)      [W].

*Full* form (the paper's variables τ, τ0): u1 − u_V = Nᵀτ0 by (18), Nᵀ = I − JᵀJ̄ᵀ, so

    (N v)ᵀ τ0 − s ≤ vᵀK_D v,    N v = v − J̄ (J v)                [W].

Both describe the same set of (v̇, τ, f, u2) once (17) and (18) hold (the tests solve both
on recorded states).  The joint friction only helps: the true Ḣ has an extra −vᵀD v.

Margin.  The right-hand sides use (1 − ζ) vᵀK_D v, i.e. the row is p_int ≤ −ζ vᵀK_D v + s.
The solvers meet an active row to ~1e-11 of its terms (vᵀM v̇ reaches 1e4-1e5 W after a
push), so with ζ = 0 the logged p_int of an active row lands anywhere in ±1e-6 W; the
default ζ = 1e-6 (:class:`~anchorwbc.controllers.passive.PassiveConfig`) keeps it ≤ 0.
The margin vanishes like ‖v‖² at rest, where the row's coefficients vanish like ‖v‖, so it
never makes the row infeasible.  (A margin ζ ≥ α/α_damping(q), α and its damping bound of
Theorem 1, would also keep the proof's V̇ ≤ −2ακV + OT with the null-space power included;
not used here.)

Feasibility.  At v = 0 the row is −s ≤ 0.  Otherwise its u2 coefficient is −J K_D v
(= −k_d ẏ1 for K_D = k_d I), so while the CoM moves u2 can always be tilted to satisfy it;
but (18) ties u2 to the CoM acceleration, which the contact forces (friction pyramids (20),
unilaterality, the contact-blending load bounds) and the torque limits (21) must realise.
When those bind — large velocities right after a push or an impact, a foot being unloaded
— the row may be infeasible; then s > 0 is the smallest violation the QP can reach.  The
slack is never dropped: it is penalised by ρ s + w s² (:class:`~anchorwbc.qp.tasks.SlackPenalty`,
an exact penalty: s = 0 whenever the row's multiplier is below ρ; the variable is the scaled
z = ρ s, so that its bound's multiplier stays ≤ 1), logged and counted.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from anchorwbc.qp.context import QPContext
from anchorwbc.qp.layout import VariableLayout


def passivity_row(ctx: QPContext, full: bool = False, margin: float = 0.0,
                  slack_scale: float = 1.0) -> tuple[np.ndarray, float]:
    """(c, hi) of the row cᵀx ≤ hi [W] for the layout's decision vector x (see the module
    docstring; ``margin`` is ζ), including the slack's −``slack_scale`` when the layout has
    one (the variable is z = s / slack_scale, see :class:`~anchorwbc.qp.tasks.SlackPenalty`)."""
    lay, model, terms = ctx.layout, ctx.model, ctx.interface
    v = model.v
    c = np.zeros(lay.n)
    kdv_v = (1.0 - margin) * float(v.dot(terms.kd * v))  # (1 − ζ) vᵀK_D v [W]
    if full:
        c[lay.tau0] = v - terms.jbar_t.T.dot(model.J.dot(v))  # N v
        hi = kdv_v
    else:
        c[lay.qdd] = model.M.dot(v)
        c[lay.u2] = -terms.uv_B.T.dot(v)
        hi = kdv_v - float(v.dot(ctx.passive - terms.uv_a))
    if lay.slack.stop > lay.slack.start:
        c[lay.slack] = -slack_scale  # s = slack_scale · z
    return c, hi


@dataclass
class PassivityConstraint:
    """The row p_int − s ≤ −ζ vᵀK_D v and the slack's bound s ≥ 0 (module docstring)."""

    full: bool = False
    margin: float = 0.0  # ζ: the row is p_int ≤ −ζ vᵀK_D v + s
    slack_scale: float = 1.0  # W per unit of the slack variable z (s = slack_scale · z)
    name: str = "passivity (p_int <= 0)"
    equality: bool = False

    def num_rows(self, layout: VariableLayout) -> int:
        return 1

    def fill(self, ctx: QPContext, rows: np.ndarray, lo: np.ndarray, hi: np.ndarray,
             first: bool = False) -> None:
        c, rhs = passivity_row(ctx, self.full, self.margin, self.slack_scale)
        rows[0] = c
        lo[0] = -np.inf
        hi[0] = rhs

    def fill_bounds(self, ctx: QPContext, lb: np.ndarray, ub: np.ndarray) -> None:
        lb[ctx.layout.slack] = 0.0
