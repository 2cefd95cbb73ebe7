"""The default constraint blocks' per-step entries in one compiled call.

:meth:`~anchorwbc.qp.problem.WholeBodyQP.assemble` asks each constraint block to refill its
rows and limits, and each bound block its bounds (their ``fill`` is the reference of what
they are).  For the blocks the controllers of this package use, with τ eliminated through
(17) (the default ``eliminate_tau``), a :class:`FusedRows` writes the same entries with one
call of :func:`anchorwbc.kernels.qp_rows.constraint_rows`, bit for bit:

* the floating-base dynamics (17): [M | −Σ J_cᵀ] and −(h + D v);
* the reduced interface (18) (the proposed controller): J̄ᵀM, −J̄ᵀB and J̄ᵀ(a − h − D v);
* the contacts (19): J_foot and −J̇_foot v per stance sole;
* the friction pyramids (20): each stance foot's load row and its corners' f_z bounds (the
  pyramid rows themselves never change and are written by the blocks on the first fill);
* the torque limits (21): the rows T of τ = T x + t0 and ∓τ_max − t0, and the context's
  (T, t0) that :meth:`~anchorwbc.qp.context.QPContext.torques` applies to the solution;
* the reduced passivity row (the ``passive`` controller): Mv, −Bᵀv, the slack's −scale and
  (1 − ζ) vᵀK_D v − vᵀ(h + Dv − a).

It applies to exactly these block types (not subclasses), each once, with the bounds of
the torque limits, the friction pyramids and (with the passivity row) the slack only; the
first fill of a QP always goes through the blocks.  Otherwise (and with the kernels off)
the blocks fill themselves.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from anchorwbc import kernels
from anchorwbc.kernels import blas
from anchorwbc.kernels import qp_rows as _rows
from anchorwbc.model import GRAVITY
from anchorwbc.qp.constraints.contact import ContactConstraint
from anchorwbc.qp.constraints.dynamics import DynamicsConstraint
from anchorwbc.qp.constraints.friction import FrictionConstraint, contact_load
from anchorwbc.qp.constraints.interface import InterfaceConstraint
from anchorwbc.qp.constraints.passivity import PassivityConstraint
from anchorwbc.qp.constraints.torque_limits import TorqueLimits
from anchorwbc.qp.context import QPContext, foot_blocks
from anchorwbc.qp.layout import VariableLayout
from anchorwbc.qp.solver import QPProblem

_TYPES = (DynamicsConstraint, InterfaceConstraint, ContactConstraint, FrictionConstraint,
          TorqueLimits, PassivityConstraint)
_F64 = np.dtype(np.float64)
_NO_FOOT = (np.zeros((6, 1)), np.zeros(6))  # placeholders of an absent stance foot
_NO_B = np.zeros((3, 3))  # J̄ᵀ B's and J̄ᵀ's placeholders without the interface (18)
_NO_JBAR = np.zeros((3, 1))


class FusedRows:
    """The compiled per-step fill of one QP's constraint blocks (module docstring)."""

    def __init__(self, blocks: dict[type, tuple], bounds: tuple, layout: VariableLayout) -> None:
        self.blocks = blocks  # block type -> (the block, its rows of C)
        self.friction_bounds, self.torque_bounds = bounds
        self.layout = layout
        self._interface = InterfaceConstraint in blocks
        self._nb = layout.nv - layout.nu  # the floating base's rows of (17)
        self._slack_col = layout.slack.start if layout.slack.stop > layout.slack.start else -1
        self._fixed: tuple | None = None  # (model and problem ids, arguments): _fixed_args

    @classmethod
    def for_blocks(cls, blocks: Sequence[tuple], bounds: Sequence,
                   layout: VariableLayout) -> FusedRows | None:
        """A :class:`FusedRows` for these (block, rows) pairs and bound blocks, or None when
        they are not the default set (module docstring) or the kernels are off."""
        if not (kernels.ENABLED and blas.AVAILABLE) or layout.with_tau:
            return None
        found: dict[type, tuple] = {}
        for con, rows in blocks:
            kind = type(con)
            if kind not in _TYPES or kind in found:
                return None
            found[kind] = (con, rows)
        required = {DynamicsConstraint, ContactConstraint, FrictionConstraint, TorqueLimits}
        if not required <= found.keys():
            return None
        interface, passivity = found.get(InterfaceConstraint), found.get(PassivityConstraint)
        if interface is not None and interface[0].full:
            return None
        if passivity is not None and (passivity[0].full or interface is None):
            return None
        kinds = [type(b) for b in bounds]
        expected = ["FrictionConstraint", "TorqueLimits"]
        if passivity is not None:  # its bound s ≥ 0 never changes: the first fill writes it
            expected = ["FrictionConstraint", "PassivityConstraint", "TorqueLimits"]
        if sorted(k.__name__ for k in kinds) != expected:
            return None
        friction = bounds[kinds.index(FrictionConstraint)]
        limits = bounds[kinds.index(TorqueLimits)]
        return cls(found, (friction, limits), layout)

    def fill(self, ctx: QPContext, p: QPProblem) -> bool:
        """Refill the blocks' per-step entries of ``p``; False (nothing written) when this
        step needs the blocks' own fill (J̄ᵀ or J̄ᵀB not as the kernel takes them)."""
        model, blocks, passive = ctx.model, self.blocks, ctx.passive
        if self._interface:
            terms = ctx.interface
            jbar_t, jbar_b, uv_a = terms.jbar_t, terms.jbar_uv_B, terms.uv_a
            uv_bt, kd = terms.uv_B.T, terms.kd
            if (jbar_b is None or not jbar_t.flags.c_contiguous or jbar_t.dtype is not _F64
                    or jbar_t.shape[0] < 2 or not uv_bt.flags.c_contiguous):
                return False
        else:
            jbar_t, jbar_b, uv_a, uv_bt, kd = _NO_JBAR, _NO_B, passive, _NO_JBAR, passive
        pas = blocks.get(PassivityConstraint)
        pas_args = ((-1, 0.0, -1, 1.0) if pas is None else
                    (pas[1].start, pas[0].margin, self._slack_col, pas[0].slack_scale))
        friction, fb = blocks[FrictionConstraint][0], self.friction_bounds
        loads = [contact_load(ctx, side) for side in self.layout.stance] + [1.0, 1.0]
        fixed = self._fixed_args(ctx, p)
        _rows.constraint_rows(
            *fixed[0], passive, jbar_t, uv_a, jbar_b,
            friction.foot_force_factor * model.mass * GRAVITY, loads[0], loads[1], fb.fz_min,
            fb.fz_max, blocks[TorqueLimits][0].scale, *fixed[1], *pas_args, ctx.model.v, kd,
            uv_bt)
        ctx.set_tau_map(fixed[2], passive[self._nb:])
        return True

    def _fixed_args(self, ctx: QPContext, p: QPProblem) -> tuple:
        """((the problem's C, cl, cu, lb, ub), the kernel's arguments that stay the same for
        one model, T's rows of C): the blocks' rows and columns and the model's arrays
        (updated in place, placeholders for an absent foot).  Cached per model and problem;
        copies of this object drop the cache (:meth:`__getstate__`)."""
        key = (id(ctx.model), id(p))
        if self._fixed is not None and self._fixed[0] == key:
            return self._fixed[1]
        model, lay, blocks = ctx.model, self.layout, self.blocks
        src, dst = foot_blocks(model, lay)
        dyn, tl = blocks[DynamicsConstraint][1], blocks[TorqueLimits][1]
        feet = [(model.feet[s].jac, model.feet[s].jdot_v) for s in lay.stance] + [_NO_FOOT] * 2
        cols = np.array([lay.normal_forces(s).start for s in lay.stance], dtype=np.int64)
        interface = blocks.get(InterfaceConstraint)
        fixed = ((p.C, p.cl, p.cu, p.lb, p.ub),
                 (model.M, model.corner_jac, src, dst, lay.qdd.start, dyn.start,
                  dyn.stop - dyn.start, -1 if interface is None else interface[1].start,
                  lay.u2.start, blocks[ContactConstraint][1].start, *feet[0], *feet[1],
                  blocks[FrictionConstraint][1].start + 4 * lay.num_corners, cols,
                  lay.points_per_foot, tl.start, model.tau_max),
                 p.C[tl])
        self._fixed = (key, fixed)
        return fixed

    def __getstate__(self) -> dict:
        """Copies and pickles drop the cached views of one model's and problem's arrays."""
        state = self.__dict__.copy()
        state["_fixed"] = None
        return state
