"""What the QP's tasks and constraints read at one control step."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from anchorwbc import kernels
from anchorwbc.kernels import qp_rows
from anchorwbc.model import NominalModel
from anchorwbc.qp.layout import VariableLayout

if TYPE_CHECKING:
    from anchorwbc.controllers.base import ControlReference
    from anchorwbc.qp.constraints.interface import InterfaceTerms


@dataclass
class SwingTarget:
    """Desired sole-frame motion of the swing foot (world frame)."""

    pos: np.ndarray  # m
    vel: np.ndarray  # m/s
    acc: np.ndarray  # m/s^2
    rot: np.ndarray  # (3, 3) desired sole orientation
    ang_vel: np.ndarray = field(default_factory=lambda: np.zeros(3))  # rad/s
    ang_acc: np.ndarray = field(default_factory=lambda: np.zeros(3))  # rad/s^2


@dataclass(slots=True)
class StepTargets:
    """The controller's own targets of one step, derived from the planner's
    :class:`~anchorwbc.controllers.base.ControlReference` (None where a controller has none)."""

    u2_des: np.ndarray | None = None  # m/s, eq. (4) (proposed controller)
    com_acc_des: np.ndarray | None = None  # m/s^2, eq. (22) (standard controller)


@dataclass(slots=True)
class QPContext:
    """Model terms, interface terms and references shared by all tasks and constraints.

    ``ref`` is the planner's reference of the step as the controller received it (stance,
    swing targets, contact blending ``load``, torso orientation); ``targets`` the
    controller's own targets (u2_des of (4) or the CoM acceleration of (22))."""

    model: NominalModel
    layout: VariableLayout
    ref: ControlReference
    targets: StepTargets = field(default_factory=StepTargets)
    # the energy-shaping interface (8), read by (18) and the passivity row (proposed only)
    interface: InterfaceTerms | None = None
    passive: np.ndarray | None = None  # h + D v [N, N m] (bias and joint friction)
    _tau_map: tuple[np.ndarray, np.ndarray] | None = None

    def __post_init__(self) -> None:
        if self.passive is None:
            self.passive = self.model.bias + self.model.damping

    def corner_offsets(self, side: str) -> np.ndarray:
        """(4, 3) world-frame offsets [m] of the sole's corners from the sole point."""
        return self.model.corner_offsets[side]

    def contact_jacobian_t(self, side: str) -> np.ndarray:
        """[J_c1ᵀ … J_c4ᵀ] (nv, 12): the sole's corner forces -> generalized forces."""
        return self.model.contact_jac[side].T

    def write_dynamics_rows(self, rows: np.ndarray, dofs: slice) -> None:
        """Write the rows ``dofs`` of (17) in x = [v̇ | … | f]: [M | −Σ J_cᵀ] (the τ and
        right-hand-side parts are the caller's)."""
        lay, model = self.layout, self.model
        if kernels.ENABLED:
            src, dst = foot_blocks(model, lay)
            qp_rows.dynamics_rows(rows, model.M, model.corner_jac, dofs.start, lay.qdd.start,
                                  src, dst)
            return
        rows[:, lay.qdd] = model.M[dofs]
        for side in lay.stance:
            np.negative(self.contact_jacobian_t(side)[dofs], out=rows[:, lay.foot_forces(side)])

    def tau_affine(self, out: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(T, t0) with τ = T x + t0 [N m] for the layout's decision vector x.

        With τ a decision variable T selects it; otherwise τ follows from the actuated rows
        of the dynamics (17): τ = M_a v̇ + (h + D v)_a − Σ (J_cᵀ)_a f.  Formed once per
        step and cached: the torque limits (21) pass their rows of the QP as ``out`` (a
        (nu, n) buffer that is zero outside T's fixed sparsity pattern), so T is written
        there in place, and :meth:`torques` applies the same T to the solution."""
        if self._tau_map is not None:
            if out is not None and out is not self._tau_map[0]:
                np.copyto(out, self._tau_map[0])
            return self._tau_map
        lay = self.layout
        t = np.zeros((lay.nu, lay.n)) if out is None else out
        if lay.with_tau:
            t[:, lay.tau] = np.eye(lay.nu)
            t0 = np.zeros(lay.nu)
        else:
            nb = lay.nv - lay.nu
            self.write_dynamics_rows(t, slice(nb, lay.nv))
            t0 = self.passive[nb:]
        self._tau_map = (t, t0)
        return self._tau_map

    def set_tau_map(self, t: np.ndarray, t0: np.ndarray) -> None:
        """Record (T, t0) of :meth:`tau_affine` written elsewhere (the torque-limit rows
        filled by :mod:`anchorwbc.qp.fused_rows`)."""
        self._tau_map = (t, t0)

    def torques(self, x: np.ndarray) -> np.ndarray:
        """Joint torques τ = T x + t0 [N m] of a solution x (:meth:`tau_affine`; x[τ]
        itself when τ is a decision variable)."""
        lay = self.layout
        if lay.with_tau:
            return x[lay.tau].copy()
        t, t0 = self.tau_affine()
        return t.dot(x) + t0


def foot_blocks(model: NominalModel, lay: VariableLayout) -> tuple[np.ndarray, np.ndarray]:
    """(rows of each stance foot in ``model.corner_jac`` (k, 2), its first force column (k,))
    for :func:`anchorwbc.kernels.qp_rows.dynamics_rows`; cached on the model per layout."""
    cache = model.__dict__.setdefault("_foot_blocks", {})
    key = (lay.stance, lay.f.start)
    blocks = cache.get(key)
    if blocks is None:
        src = np.array([model.contact_rows[s] for s in lay.stance], dtype=np.int64)
        src = src.reshape(len(lay.stance), 2)
        dst = np.array([lay.foot_forces(s).start for s in lay.stance], dtype=np.int64)
        blocks = cache[key] = (src, dst)
    return blocks
