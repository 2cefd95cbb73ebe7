"""The default task set's cost in one compiled call: when it applies, and its inputs.

:meth:`~anchorwbc.qp.problem.WholeBodyQP.assemble` builds the structured cost
½ xᵀ(D + RᵀR)x + gᵀx from the tasks one by one (each task's ``residual`` is the reference
of what its term is).  For the task set that the controllers of this package use, a
:class:`FusedCost` writes the same R, target and g with one call of
:func:`anchorwbc.kernels.cost.cost_terms`, bit for bit (that module's docstring), and leaves
the diagonal D and the term structure's buffers to the QP as before.

It applies when every task is of one of the default types, *exactly* (a subclass may
redefine its residual), at most one of each, in any order: the CoM acceleration (22) or the
CoM-model input (15), the swing foot (16), the torso orientation, the angular momentum, the
posture, the passivity slack's penalty, and regularisations of a block of variables (the
identity; not the τ regularisation with τ eliminated, whose rows are the map T of (17)).
Per step it also needs at most one swing foot and C-ordered float64 rotation matrices.
Otherwise (and with the kernels off) :meth:`~anchorwbc.qp.fused_cost.FusedCost.terms`
returns None and the tasks assemble the cost.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from anchorwbc import kernels
from anchorwbc.kernels import cost as _cost
from anchorwbc.model import GRAVITY
from anchorwbc.qp.context import QPContext
from anchorwbc.qp.layout import VariableLayout
from anchorwbc.qp.tasks.angular_momentum import AngularMomentumTask, arm_blocks
from anchorwbc.qp.tasks.com_acceleration import ComAccelerationTask
from anchorwbc.qp.tasks.com_input import ComInputTask
from anchorwbc.qp.tasks.orientation import TorsoOrientationTask
from anchorwbc.qp.tasks.posture import PostureTask
from anchorwbc.qp.tasks.regularization import Regularization
from anchorwbc.qp.tasks.slack_penalty import SlackPenalty
from anchorwbc.qp.tasks.swing_foot import SwingFootTask

_KINDS = {ComAccelerationTask: "com_acc", ComInputTask: "com_input", SwingFootTask: "swing",
          TorsoOrientationTask: "torso", AngularMomentumTask: "am", PostureTask: "posture",
          SlackPenalty: "slack", Regularization: "reg"}
_G_UP = np.array([0.0, 0.0, GRAVITY])
_Z3, _I3 = np.zeros(3), np.eye(3)  # placeholders of an absent swing target
_F64 = np.dtype(np.float64)


class FusedCost:
    """The compiled cost of one QP's task list (module docstring);
    :meth:`~anchorwbc.qp.fused_cost.FusedCost.for_tasks` says whether the list qualifies."""

    def __init__(self, tasks: Sequence, layout: VariableLayout) -> None:
        self.tasks = list(tasks)
        self.layout = layout
        self.by_kind = {_KINDS[type(t)]: t for t in self.tasks if _KINDS[type(t)] != "reg"}
        self._plans: dict[tuple, tuple] = {}  # situation -> (key, diag terms, row offsets)
        self._fixed_args: dict[tuple, tuple] = {}  # see _fixed
        self._com_a: np.ndarray | None = None

    @classmethod
    def for_tasks(cls, tasks: Sequence, layout: VariableLayout) -> FusedCost | None:
        """A :class:`FusedCost` for these tasks, or None when they are not the default set
        (module docstring) or the kernels are off."""
        if not (kernels.ENABLED and _cost.AVAILABLE):
            return None
        kinds = [_KINDS.get(type(t)) for t in tasks]
        if None in kinds or "torso" not in kinds:
            return None
        single = [k for k in kinds if k != "reg"]
        if len(single) != len(set(single)) or {"com_acc", "com_input"} <= set(single):
            return None
        for task in tasks:  # the τ regularisation's rows are T of (17) when τ is eliminated
            if type(task) is Regularization and task.block == "tau" and not layout.with_tau:
                if task.weight != 0.0:
                    return None
        return cls(tasks, layout)

    # -- per step -----------------------------------------------------------------------
    def terms(self, ctx: QPContext) -> tuple | None:
        """(term structure key, diagonal terms, kernel arguments) of this step, or None when
        the step needs the generic path (two swing feet, a non-C rotation, a τ
        regularisation switched on with τ eliminated); :meth:`write` takes the arguments."""
        lay, ref = ctx.layout, ctx.ref
        swing_side = None
        for side in ref.swing:
            if side not in lay.stance:
                if swing_side is not None:
                    return None
                swing_side = side
        weights = tuple(t.weight for t in self.tasks)
        situation = (swing_side, ctx.targets.com_acc_des is None, ctx.targets.u2_des is None,
                     weights)
        plan = self._plans.get(situation)
        if plan is None:
            plan = self._plans[situation] = self._plan(ctx, swing_side)
        if plan is False:
            return None
        key, diag, offsets = plan
        args = self._arguments(ctx, swing_side, offsets)
        return None if args is None else (key, diag, args)

    def _plan(self, ctx: QPContext, swing_side: str | None) -> tuple | bool:
        """The step's term structure as the generic path forms it: the non-identity terms
        (col start, col stop, rows, 2w) in task order, the identity terms (start, stop,
        2w), and each fused term's first row (−1: absent) and 2w."""
        lay = ctx.layout
        key, diag = [], []
        offsets = {"com_row": -1, "u2_col": -1, "u2_w2": 0.0, "swing_row": -1,
                   "torso_row": -1, "am_row": -1, "post_col": -1, "post_w2": 0.0,
                   "slack_col": -1}
        row = 0
        for task in self.tasks:
            if task.weight == 0.0:
                continue
            w2 = 2.0 * task.weight
            kind = _KINDS[type(task)]
            if kind == "com_acc":
                if ctx.targets.com_acc_des is None or not lay.stance:
                    continue
                key.append((lay.f.start, lay.f.stop, 3, w2))
                offsets["com_row"], row = row, row + 3
            elif kind == "com_input":
                if ctx.targets.u2_des is None or lay.u2.stop == lay.u2.start:
                    continue
                diag.append((lay.u2.start, lay.u2.stop, w2))
                offsets["u2_col"], offsets["u2_w2"] = lay.u2.start, w2
            elif kind == "swing":
                if swing_side is None:
                    continue
                key.append((lay.qdd.start, lay.qdd.stop, 6, w2))
                offsets["swing_row"], row = row, row + 6
            elif kind == "torso":
                key.append((lay.qdd.start, lay.qdd.stop, 3, w2))
                offsets["torso_row"], row = row, row + 3
            elif kind == "am":
                if not lay.stance:
                    continue
                key.append((lay.f.start, lay.f.stop, 3, w2))
                offsets["am_row"], row = row, row + 3
            elif kind == "posture":
                diag.append((lay.qdd.start + 6, lay.qdd.stop, w2))
                offsets["post_col"], offsets["post_w2"] = lay.qdd.start + 6, w2
            elif kind == "slack":
                if lay.slack.stop == lay.slack.start:
                    continue
                diag.append((lay.slack.start, lay.slack.stop, w2))
                offsets["slack_col"] = lay.slack.start
            else:  # a regularisation: the identity on its block, b = 0
                if task.block == "tau" and not lay.with_tau:
                    return False
                cols = getattr(lay, task.block)
                if cols.stop != cols.start:
                    diag.append((cols.start, cols.stop, w2))
        if row < 2:  # the kernel's product needs R with more than one row
            return False
        return tuple(key), tuple(diag), offsets

    @staticmethod
    def write(g: np.ndarray, rows: np.ndarray, target: np.ndarray, scale: np.ndarray,
              args: tuple) -> None:
        """R, target and g of the step (``g`` zeroed, the buffers of the step's term
        structure) by :func:`anchorwbc.kernels.cost.cost_terms`."""
        _cost.cost_terms(g, rows, target, scale, *args)

    def _arguments(self, ctx: QPContext, swing_side: str | None, o: dict) -> tuple | None:
        """The kernel's arguments after the buffers (None: a rotation is not C float64):
        this step's references and gains, then the fixed part (:meth:`_fixed`)."""
        ref, kinds, targets = ctx.ref, self.by_kind, ctx.targets
        torso_rot = ref.torso_rot
        if not (torso_rot.flags.c_contiguous and torso_rot.dtype is _F64):
            return None
        t_task = kinds["torso"]
        if swing_side is not None:
            tgt, s_task = ref.swing[swing_side], kinds["swing"]
            if not (tgt.rot.flags.c_contiguous and tgt.rot.dtype is _F64):
                return None
            swing = (tgt.pos, tgt.vel, tgt.acc, tgt.rot, tgt.ang_vel, tgt.ang_acc,
                     torso_rot, s_task.kp, s_task.kd, s_task.kp_rot, s_task.kd_rot)
        else:
            swing = (_Z3, _Z3, _Z3, _I3, _Z3, _Z3, torso_rot, 0.0, 0.0, 0.0, 0.0)
        am, post, slack = kinds.get("am"), kinds.get("posture"), kinds.get("slack")
        # 2w b of the slack's term, b = −ρ·scale / (2 w_z) (SlackPenalty.residual)
        slack_wb = (0.0 if o["slack_col"] < 0 else
                    2.0 * slack.weight * (-slack.linear / (2.0 * slack.weight)))
        com_acc = _G_UP if o["com_row"] < 0 else np.asarray(targets.com_acc_des, dtype=float)
        u2_des = _G_UP if o["u2_col"] < 0 else np.asarray(targets.u2_des, dtype=float)
        fixed = self._fixed(ctx, swing_side, o)
        if fixed is None:
            return None
        return (com_acc, u2_des, *swing, t_task.kp, t_task.kd,
                0.0 if am is None else am.gain, 0.0 if post is None else post.kp,
                0.0 if post is None else post.kd, slack_wb, *fixed)

    def _fixed(self, ctx: QPContext, swing_side: str | None, o: dict) -> tuple | None:
        """The arguments that stay the same for one model and term structure (the layout is
        the QP's own): the terms' rows and columns, and the model's arrays (updated in
        place); None when a frame rotation of the model is not C float64."""
        model, lay = ctx.model, ctx.layout
        key = (id(model), swing_side, tuple(o.values()))
        fixed = self._fixed_args.get(key)
        if fixed is not None:
            return fixed
        torso = model.torso
        foot = model.feet[swing_side] if swing_side is not None else torso
        if not all(r.flags.c_contiguous and r.dtype is _F64 for r in (foot.rot, torso.rot)):
            return None
        if lay.stance:
            offsets, arms = arm_blocks(model, lay)
            sites = np.array([model.sole_sites[side] for side in lay.stance], dtype=np.int64)
        else:
            offsets, arms = model.corner_offsets_stack, np.zeros((0, 2), dtype=np.int64)
            sites = np.zeros(0, dtype=np.int64)
        fixed = self._fixed_args[key] = (
            o["com_row"], lay.f.start, o["u2_col"], o["u2_w2"], o["swing_row"],
            lay.qdd.start, o["torso_row"], o["am_row"], o["post_col"], o["post_w2"],
            o["slack_col"], self._com_acc_rows(model.mass, lay.num_corners), _G_UP, foot.pos,
            foot.rot, foot.vel, foot.jdot_v, foot.jac, torso.rot, torso.vel, torso.jdot_v,
            torso.jac, offsets, arms, model.data.site_xpos, sites, model.com,
            model.angular_momentum, model.q_nominal, model.q, model.v)
        return fixed

    def __getstate__(self) -> dict:
        """Copies and pickles drop the caches: their arrays are views of one model's
        buffers (rebuilt on first use)."""
        state = self.__dict__.copy()
        state["_plans"], state["_fixed_args"], state["_com_a"] = {}, {}, None
        return state

    def _com_acc_rows(self, mass: float, corners: int) -> np.ndarray:
        """tile(I/m) (3, 3k), as :class:`ComAccelerationTask` forms it (a (3, 3) dummy
        without contacts)."""
        a = self._com_a
        if a is None or a.shape[1] != 3 * max(corners, 1) or a[0, 0] != 1.0 / mass:
            a = self._com_a = np.tile(np.eye(3) / mass, (1, max(corners, 1)))
        return a



