"""Kernels of the QP's task residuals (the targets b of the cost terms w ‖A x − b‖²).

* :func:`swing_acceleration` — eq. (16): the swing sole's desired J v̇ = ẍ_des − J̇ v, with
  ẍ_des = a_ff + Kp (p_des − p) + Kd (v_des − v) and α_ff + Kp_r log(R_des Rᵀ) + Kd_r (ω_des − ω);
* :func:`orientation_acceleration` — the torso task: Kp log(R_des Rᵀ) − (Kd ω + J̇_ω v);
* :func:`contact_moment_rows` — the angular-momentum task's rows [skew(r_1) … skew(r_k)]
  with r_j = o_j + (p_foot − x_com), the contact points' arms about the CoM
  (k̇_G = Σ_j r_j × f_j).

Each performs the NumPy form's operations in its order (the rotation error through MuJoCo's
own functions and NumPy's BLAS, :mod:`anchorwbc.kernels.blas`): bit-identical.  Sizes
come from the arrays (any number of contact points per foot).
"""

from __future__ import annotations

import numpy as np

from anchorwbc.kernels import blas, jit

AVAILABLE = blas.AVAILABLE


def fits(*matrices: np.ndarray) -> bool:
    """Whether the kernels apply to these rotation matrices (C-ordered float64, as NumPy
    would multiply them without a transposed BLAS call)."""
    return AVAILABLE and all(m.flags.c_contiguous and m.dtype == np.float64 for m in matrices)


@jit
def swing_acceleration(pos_des: np.ndarray, vel_des: np.ndarray, acc_des: np.ndarray,
                       rot_des: np.ndarray, ang_vel_des: np.ndarray, ang_acc_des: np.ndarray,
                       pos: np.ndarray, rot: np.ndarray, vel: np.ndarray, jdot_v: np.ndarray,
                       kp: float, kd: float, kp_rot: float, kd_rot: float) -> np.ndarray:
    b = np.empty(6)
    swing_acceleration_into(b, pos_des, vel_des, acc_des, rot_des, ang_vel_des, ang_acc_des,
                            pos, rot, vel, jdot_v, kp, kd, kp_rot, kd_rot)
    return b


@jit
def swing_acceleration_into(b: np.ndarray, pos_des: np.ndarray, vel_des: np.ndarray,
                            acc_des: np.ndarray, rot_des: np.ndarray, ang_vel_des: np.ndarray,
                            ang_acc_des: np.ndarray, pos: np.ndarray, rot: np.ndarray,
                            vel: np.ndarray, jdot_v: np.ndarray, kp: float, kd: float,
                            kp_rot: float, kd_rot: float) -> None:
    """:func:`swing_acceleration` into ``b`` (6,) (called from kernels only)."""
    err = blas.rotation_error(rot_des, rot)
    for i in range(3):
        b[i] = kp * (pos_des[i] - pos[i]) + kd * (vel_des[i] - vel[i])
        b[3 + i] = err[i] * kp_rot
        b[3 + i] += kd_rot * (ang_vel_des[i] - vel[3 + i])
        b[i] += acc_des[i]
        b[3 + i] += ang_acc_des[i]
    for i in range(6):
        b[i] -= jdot_v[i]


@jit
def orientation_acceleration(rot_des: np.ndarray, rot: np.ndarray, ang_vel: np.ndarray,
                             ang_jdot_v: np.ndarray, kp: float, kd: float) -> np.ndarray:
    acc = np.empty(3)
    orientation_acceleration_into(acc, rot_des, rot, ang_vel, ang_jdot_v, kp, kd)
    return acc


@jit
def orientation_acceleration_into(acc: np.ndarray, rot_des: np.ndarray, rot: np.ndarray,
                                  ang_vel: np.ndarray, ang_jdot_v: np.ndarray, kp: float,
                                  kd: float) -> None:
    """:func:`orientation_acceleration` into ``acc`` (3,) (called from kernels only)."""
    err = blas.rotation_error(rot_des, rot)
    for i in range(3):
        acc[i] = kp * err[i] - (kd * ang_vel[i] + ang_jdot_v[i])


@jit
def contact_moment_rows(offsets: np.ndarray, rows: np.ndarray, foot_pos: np.ndarray,
                        com: np.ndarray) -> np.ndarray:
    """[skew(r_1) … skew(r_k)] (3, 3k) for the contact points of the stance feet: foot j's
    offsets are ``offsets[rows[j, 0]:rows[j, 1]]``, its sole point ``foot_pos[j]``."""
    k = 0
    for j in range(rows.shape[0]):
        k += rows[j, 1] - rows[j, 0]
    out = np.zeros((3, 3 * k))
    c = 0
    for j in range(rows.shape[0]):
        t0 = foot_pos[j, 0] - com[0]
        t1 = foot_pos[j, 1] - com[1]
        t2 = foot_pos[j, 2] - com[2]
        for i in range(rows[j, 0], rows[j, 1]):
            px, py, pz = offsets[i, 0] + t0, offsets[i, 1] + t1, offsets[i, 2] + t2
            out[0, 3 * c + 1], out[0, 3 * c + 2] = -pz, py
            out[1, 3 * c], out[1, 3 * c + 2] = pz, -px
            out[2, 3 * c], out[2, 3 * c + 1] = -py, px
            c += 1
    return out


def warmup() -> None:
    if not blas.AVAILABLE:
        return
    e, v = np.eye(3), np.zeros(3)
    swing_acceleration(v, v, v, e, v, v, v, e, np.zeros(6), np.zeros(6), 1.0, 1.0, 1.0, 1.0)
    orientation_acceleration(e, e, v, v, 1.0, 1.0)
    contact_moment_rows(np.zeros((4, 3)), np.array([[0, 4]]), np.zeros((1, 3)), v)
