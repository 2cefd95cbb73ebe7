"""The planner's per-step output: the reference a controller tracks at time t.

:class:`WalkReference` turns a gait schedule (:mod:`anchorwbc.planning.gait`) and a LIP plan
(:mod:`anchorwbc.planning.lip_plan`) into one
:class:`~anchorwbc.controllers.base.ControlReference` per control step.  It reads the robot's
*state* (its feet's contacts and, for early touchdown, the sole poses in it), never the
simulated world.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from anchorwbc.constants import SIDES
from anchorwbc.controllers.base import ControlReference
from anchorwbc.planning.gait import GaitSchedule, GaitSegment
from anchorwbc.planning.lip_plan import LipPlan
from anchorwbc.planning.swing import SwingTrajectory
from anchorwbc.qp.context import SwingTarget

if TYPE_CHECKING:  # the reference reads a state; it does not need the world's module
    from anchorwbc.world import RobotState

__all__ = ["WalkReference", "min_jerk"]


def min_jerk(s: float) -> tuple[float, float]:
    """Minimum-jerk blend 10s³ − 15s⁴ + 6s⁵ and its derivative at s ∈ [0, 1] (clamped
    outside): the template's height ramp and the standing reference's transition."""
    s = min(max(s, 0.0), 1.0)
    return 10 * s**3 - 15 * s**4 + 6 * s**5, 30 * s**2 - 60 * s**3 + 30 * s**4


def _rz(yaw: float) -> np.ndarray:
    """(3, 3) rotation about z by ``yaw`` [rad]."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0]).reshape(3, 3)


class _YawRotation:
    """:func:`_rz` remembering the last yaw (a swing's yaw is constant when it does not
    turn)."""

    def __init__(self) -> None:
        self._yaw = math.nan  # rad; NaN: nothing cached
        self._rot = np.eye(3)

    def __call__(self, yaw: float) -> np.ndarray:
        """A fresh (3, 3) array equal to ``_rz(yaw)``."""
        # same yaw, including the sign of zero (so the matrix is bit-identical)
        if not (yaw == self._yaw and math.copysign(1.0, yaw) == math.copysign(1.0, self._yaw)):
            self._yaw, self._rot = yaw, _rz(yaw)
        return self._rot.copy()


def _mean(values: list[float]) -> float:
    """Arithmetic mean, summed left to right like ``np.mean`` of a short list."""
    total = values[0]
    for x in values[1:]:
        total += x
    return total / len(values)


class WalkReference:
    """Turns the gait schedule and LIP plan into per-step controller references.

    Per call: the LIP sample (``p_lip``, ``v_lip``, ``a_lip`` [m, m/s, m/s²]; z blended from
    the start CoM height to the plan's over ``ramp_s`` [s] by a minimum-jerk profile), the
    stance feet and their loads, the swing target and the torso rotation (about z by the
    mean stance-foot yaw).  The gait's discrete state comes from its cached
    :class:`~anchorwbc.planning.gait.GaitSegment`; every returned array is a fresh one."""

    def __init__(self, gait: GaitSchedule, lip: LipPlan, z_start: float, ramp_s: float,
                 control_dt: float = 0.0):
        self.gait, self.lip = gait, lip
        self.control_dt = control_dt
        self.z_offset = float(z_start - lip.p[0, 2])  # m
        self.ramp_s = max(ramp_s, 1e-6)
        self._ramp_done = min_jerk(1.0)  # (s, ds/dτ) once the height blend is over
        self._swing_rot = _YawRotation()
        self._torso_segment: GaitSegment | None = None  # segment of self._torso_matrix
        self._torso_matrix = np.eye(3)

    def __call__(self, t: float, state: RobotState) -> ControlReference:
        gait = self.gait
        if gait.early_touchdown:
            self._report_contacts(t, state)
        seg = gait.segment(t)
        p, v, a = self._lip_sample(t)
        targets = {}
        if seg.swing is not None and seg.swing_trajectory is not None:
            targets[seg.swing] = self._swing_target(seg.swing_trajectory, t)
        return ControlReference(p_lip=np.array(p), v_lip=np.array(v), a_lip=np.array(a),
                                stance=seg.stance, swing=targets, load=self._loads(t, seg),
                                torso_rot=self._torso_rotation(seg))

    def _report_contacts(self, t: float, state: RobotState) -> None:
        """Early touchdown: pass the state's foot contacts (and sole poses) to the gait."""
        for side in SIDES:
            foot = state.feet[side]
            if foot.in_contact:
                self.gait.report_contact(t, side, True, position=foot.sole_position,
                                         yaw=foot.sole_yaw)

    def _lip_sample(self, t: float) -> tuple[list[float], list[float], list[float]]:
        """LIP (p, v, a) at t [s] with the initial minimum-jerk height blend on z."""
        p, v, a = self.lip.sample_lists(t)
        tau = t / self.ramp_s
        s, ds = self._ramp_done if tau >= 1.0 else min_jerk(tau)  # min_jerk clamps τ
        p[2] += self.z_offset * (1.0 - s)
        v[2] -= self.z_offset * ds / self.ramp_s
        return p, v, a

    def _swing_target(self, traj: SwingTrajectory, t: float) -> SwingTarget:
        """Desired sole motion of a swing at t [s]."""
        sm = traj.sample(t)
        return SwingTarget(pos=sm.pos, vel=sm.vel, acc=sm.acc, rot=self._swing_rot(sm.yaw),
                           ang_vel=np.array([0.0, 0.0, sm.yaw_rate]),
                           ang_acc=np.array([0.0, 0.0, sm.yaw_acc]))

    def _loads(self, t: float, seg: GaitSegment) -> dict[str, float]:
        """Contact weight per stance foot.  In double support it looks one control period
        ahead: the torques are held for that period, so a foot about to lift off is
        already unloaded when it is released."""
        weight = self.gait.foothold_weight
        if not (self.control_dt and seg.swing is None):
            return {side: float(weight(hold, t))
                    for side, hold in zip(seg.stance, seg.footholds, strict=True)}
        t_ahead = t + self.control_dt
        ahead = self.gait.segment(t_ahead)
        holds_ahead = dict(zip(ahead.stance, ahead.footholds, strict=True))
        load = {}
        for side, hold in zip(seg.stance, seg.footholds, strict=True):
            hold_ahead = holds_ahead.get(side)
            w_ahead = 0.0 if hold_ahead is None else weight(hold_ahead, t_ahead)
            load[side] = float(min(weight(hold, t), w_ahead))
        return load

    def _torso_rotation(self, seg: GaitSegment) -> np.ndarray:
        """(3, 3) rotation about z by the mean yaw of the stance footholds (fresh copy)."""
        if seg is not self._torso_segment:
            self._torso_segment = seg
            self._torso_matrix = _rz(_mean([h.yaw for h in seg.footholds] or [0.0]))
        return self._torso_matrix.copy()
