"""Torso orientation task  w ‖J_ω,torso v̇ + J̇_ω v − ω̇_des‖², ω̇_des = Kp log(R_des R^T) − Kd ω."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from anchorwbc.qp.context import QPContext


def rotation_error(r_des: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Rotation vector (world frame) [rad] of R_des R^T: the rotation taking R to R_des."""
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, (r_des @ r.T).ravel())
    err = np.zeros(3)
    mujoco.mju_quat2Vel(err, q, 1.0)
    return err


@dataclass
class TorsoOrientationTask:
    weight: float = 10.0
    kp: float = 100.0  # 1/s^2
    kd: float = 20.0  # 1/s
    name: str = "torso orientation"

    def residual(self, ctx: QPContext) -> tuple[slice, np.ndarray, np.ndarray] | None:
        torso = ctx.model.torso
        acc = self.kp * rotation_error(ctx.refs.torso_rot, torso.rot) - self.kd * torso.vel[3:6]
        return ctx.layout.qdd, torso.jac[3:6], acc - torso.jdot_v[3:6]
