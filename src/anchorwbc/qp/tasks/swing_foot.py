"""Eq. (16): swing-foot tracking  w2 ‖J_foot v̇ + J̇_foot v − ẍ_foot^des‖².

The desired 6-D sole acceleration is feedforward plus PD feedback on the sole-frame pose:
a_lin = a_ff + Kp (p_des − p) + Kd (v_des − v) and a_ang = α_ff + Kp_r log(R_des R^T)
+ Kd_r (ω_des − ω) [m/s^2, rad/s^2], all in world coordinates.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from anchorwbc.qp.context import QPContext
from anchorwbc.qp.tasks.orientation import rotation_error


@dataclass
class SwingFootTask:
    weight: float = 100.0
    kp: float = 400.0  # 1/s^2
    kd: float = 40.0  # 1/s
    kp_rot: float = 200.0
    kd_rot: float = 28.0
    name: str = "swing foot (16)"

    def residual(self, ctx: QPContext) -> tuple[slice, np.ndarray, np.ndarray] | None:
        swing = {s: t for s, t in ctx.refs.swing.items() if s not in ctx.layout.stance}
        if not swing:
            return None
        rows_a, rows_b = [], []
        for side, target in swing.items():
            foot = ctx.model.feet[side]
            acc_lin = target.acc + self.kp * (target.pos - foot.pos) + self.kd * (
                target.vel - foot.vel[0:3])
            acc_ang = target.ang_acc + self.kp_rot * rotation_error(target.rot, foot.rot) + (
                self.kd_rot * (target.ang_vel - foot.vel[3:6]))
            rows_a.append(foot.jac)
            rows_b.append(np.concatenate([acc_lin, acc_ang]) - foot.jdot_v)
        return ctx.layout.qdd, np.vstack(rows_a), np.concatenate(rows_b)
