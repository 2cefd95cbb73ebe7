"""Swing-foot task (16): ẍ_des − J̇v with PD feedback on the sole pose, checked against
MuJoCo's own site Jacobian, site pose and a finite-difference J̇v."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from mujoco_truth import perturbed_state, reference, rotvec_matrix, rotvec_of

from anchorwbc.qp.context import SwingTarget
from anchorwbc.qp.tasks import SwingFootTask

GAINS = {"kp": 310.0, "kd": 37.0, "kp_rot": 170.0, "kd_rot": 23.0}  # not the defaults
OFFSET = np.array([0.03, -0.02, 0.05])  # m, p_des − p
THETA = np.array([0.10, -0.06, 0.15])  # rad, R_des = Exp(θ) R
VEL_DES = np.array([0.2, -0.1, 0.3])
ACC_DES = np.array([1.0, 2.0, -0.5])
W_DES = np.array([0.3, -0.2, 0.1])
ALPHA_DES = np.array([-1.0, 0.5, 2.0])


def _target(truth, side, moving=True) -> SwingTarget:
    pos, rot = truth.site_pose(side)
    z = np.zeros(3)
    return SwingTarget(pos=pos + OFFSET, vel=VEL_DES if moving else z,
                       acc=ACC_DES if moving else z, rot=rotvec_matrix(THETA) @ rot,
                       ang_vel=W_DES if moving else z, ang_acc=ALPHA_DES if moving else z)


def _expected(truth, side, q, v, gains) -> np.ndarray:
    """kp (p_des − p) + kd (v_des − v) + a_ff − J̇v, and likewise for the rotation, from
    MuJoCo's frame data."""
    truth.set(q, v)
    twist = truth.site_jac(side) @ v
    jdv = truth.jdot_v(lambda: truth.site_jac(side), q, v)
    lin = gains["kp"] * OFFSET + gains["kd"] * (VEL_DES - twist[0:3]) + ACC_DES - jdv[0:3]
    ang = gains["kp_rot"] * THETA + gains["kd_rot"] * (W_DES - twist[3:6]) + ALPHA_DES - jdv[3:6]
    return np.concatenate([lin, ang])


@pytest.mark.parametrize("side", ["left", "right"])
def test_target_acceleration_is_pd_on_the_sole_pose(truth, make_ctx, side):
    q, v = perturbed_state(truth, seed=1)
    truth.set(q, v)
    stance = tuple(s for s in ("left", "right") if s != side)
    refs = reference(stance=stance, swing={side: _target(truth, side)})
    ctx = make_ctx(q, v, refs)
    cols, a, b = SwingFootTask(**GAINS).residual(ctx)
    assert cols == ctx.layout.qdd
    np.testing.assert_allclose(a, truth.site_jac(side), atol=1e-12)
    np.testing.assert_allclose(b, _expected(truth, side, q, v, GAINS), rtol=0, atol=1e-6)


def test_each_gain_scales_its_own_error_term(truth, make_ctx):
    q, v = perturbed_state(truth, seed=2)
    truth.set(q, v)
    twist = truth.site_jac("right") @ v
    refs = reference(stance=("left",), swing={"right": _target(truth, "right")})
    ctx = make_ctx(q, v, refs)
    base = SwingFootTask(**GAINS).residual(ctx)[2]
    # the error each gain multiplies (zero in the other block)
    errors = {"kp": np.r_[OFFSET, np.zeros(3)], "kd": np.r_[VEL_DES - twist[0:3], np.zeros(3)],
              "kp_rot": np.r_[np.zeros(3), THETA], "kd_rot": np.r_[np.zeros(3), W_DES - twist[3:6]]}
    for name, err in errors.items():
        gains = {**GAINS, name: 3.0 * GAINS[name]}
        b = SwingFootTask(**gains).residual(ctx)[2]
        np.testing.assert_allclose(b - base, 2.0 * GAINS[name] * err, rtol=0, atol=1e-9,
                                   err_msg=name)


def test_feedback_moves_the_foot_toward_its_target(truth, make_ctx):
    """At rest, the task's least-squares acceleration reduces both the position and the
    orientation error of the sole (measured on MuJoCo's kinematics after a short motion)."""
    q, _ = perturbed_state(truth, seed=3)
    v = np.zeros(truth.nv)
    truth.set(q, v)
    target = _target(truth, "right", moving=False)
    refs = reference(stance=("left",), swing={"right": target})
    ctx = make_ctx(q, v, refs)
    _, a, b = SwingFootTask(**GAINS).residual(ctx)
    # at rest, the target acceleration points along the errors with the gains as factors
    np.testing.assert_allclose(b, np.r_[GAINS["kp"] * OFFSET, GAINS["kp_rot"] * THETA],
                               rtol=1e-9, atol=1e-9)
    qdd = np.linalg.lstsq(truth.site_jac("right"), b, rcond=None)[0]
    dt = 0.05
    q1 = q.copy()
    mujoco.mj_integratePos(truth.m, q1, 0.5 * dt * qdd, dt)  # q ⊕ ½ v̇ dt²
    truth.set(q1, v)
    pos, rot = truth.site_pose("right")
    pos_err = np.linalg.norm(target.pos - pos)
    rot_err = np.linalg.norm(rotvec_of(target.rot @ rot.T))
    assert pos_err < 0.9 * np.linalg.norm(OFFSET)
    assert rot_err < 0.9 * np.linalg.norm(THETA)
    truth.set(q, v)


def test_stance_feet_are_not_tracked_and_two_swing_feet_stack(truth, make_ctx):
    q, v = perturbed_state(truth, seed=4)
    truth.set(q, v)
    swing = {"right": _target(truth, "right"), "left": _target(truth, "left")}
    task = SwingFootTask(**GAINS)
    # a target for a stance foot is ignored
    assert task.residual(make_ctx(q, v, reference(stance=("left", "right"),
                                                  swing=swing))) is None
    assert task.residual(make_ctx(q, v, reference(stance=("left",)))) is None
    # flight: both feet, rows in the order of the targets
    cols, a, b = task.residual(make_ctx(q, v, reference(stance=(), swing=swing)))
    truth.set(q, v)
    np.testing.assert_allclose(a, np.vstack([truth.site_jac("right"), truth.site_jac("left")]),
                               atol=1e-12)
    expected = np.concatenate([_expected(truth, s, q, v, GAINS) for s in ("right", "left")])
    np.testing.assert_allclose(b, expected, rtol=0, atol=1e-6)
