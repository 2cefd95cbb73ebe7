"""Decision-variable layout of the whole-body QP for one contact structure.

x = [ v̇ (nv) | τ (nu) | f (3 per corner, ``points_per_foot`` corners per stance foot, 4 by
      default: the nominal model's ``points_per_foot``) | u2 (3) | τ0 (nv) | s (1) ]

τ is a decision variable only with ``with_tau``; otherwise it is eliminated through the
actuated rows of the dynamics (17), τ = M_a v̇ + h_a − (Σ J_cᵀ f)_a (see
:meth:`anchorwbc.qp.context.QPContext.tau_affine`), which leaves 6 rows of (17).  τ0 (the
null-space torque of eq. 18) is present only in the paper's *full* formulation; the
default *reduced* formulation removes it exactly (see
:mod:`anchorwbc.qp.constraints.interface`).  Contact forces f_cj are world-frame forces at
the corners of each stance sole, foot by foot in the order of ``stance``.  The slack s ≥ 0
[W] of the passivity row is present only with ``with_slack`` (the ``passive`` controller,
:mod:`anchorwbc.qp.constraints.passivity`); without it the layout is the same as before the
slack existed (it comes last, so no other block moves).
"""

from __future__ import annotations

from dataclasses import dataclass, field

CORNERS_PER_FOOT = 4  # the default: a sole's four corners


@dataclass(frozen=True)
class VariableLayout:
    nv: int
    nu: int
    stance: tuple[str, ...]
    with_u2: bool = True
    with_tau0: bool = False
    with_tau: bool = True
    with_slack: bool = False
    points_per_foot: int = CORNERS_PER_FOOT
    qdd: slice = field(init=False)
    tau: slice = field(init=False)
    f: slice = field(init=False)
    u2: slice = field(init=False)
    tau0: slice = field(init=False)
    slack: slice = field(init=False)
    n: int = field(init=False)

    def __post_init__(self) -> None:
        i = 0

        def take(k: int) -> slice:
            nonlocal i
            s = slice(i, i + k)
            i += k
            return s

        object.__setattr__(self, "qdd", take(self.nv))
        object.__setattr__(self, "tau", take(self.nu if self.with_tau else 0))
        object.__setattr__(self, "f", take(3 * self.points_per_foot * len(self.stance)))
        object.__setattr__(self, "u2", take(3 if self.with_u2 else 0))
        object.__setattr__(self, "tau0", take(self.nv if self.with_tau0 else 0))
        object.__setattr__(self, "slack", take(1 if self.with_slack else 0))
        object.__setattr__(self, "n", i)

    def foot_forces(self, side: str) -> slice:
        """Slice of the 3n corner-force components of one stance foot (12 by default)."""
        k = self.stance.index(side)
        start = self.f.start + 3 * self.points_per_foot * k
        return slice(start, start + 3 * self.points_per_foot)

    def normal_forces(self, side: str) -> slice:
        """Slice (stride 3) of the corners' normal components f_z of one stance foot."""
        fs = self.foot_forces(side)
        return slice(fs.start + 2, fs.stop, 3)

    @property
    def num_corners(self) -> int:
        return self.points_per_foot * len(self.stance)
