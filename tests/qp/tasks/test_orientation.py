"""Torso orientation task: ω̇_des = Kp log(R_des Rᵀ) − Kd ω − J̇_ω v, against MuJoCo's torso
body Jacobian and a finite-difference J̇_ω v; rotation_error's sign convention."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from mujoco_truth import StepInput, perturbed_state, reference, rotvec_matrix, rotvec_of

from anchorwbc.qp.tasks import TorsoOrientationTask, rotation_error

GAINS = {"kp": 130.0, "kd": 17.0}  # not the defaults
THETA = np.array([-0.08, 0.12, 0.05])  # rad: R_des = Exp(θ) R


@pytest.mark.parametrize("theta", [[0.3, 0.0, 0.0], [0.0, -0.2, 0.0], [0.1, -0.2, 0.25],
                                   [-1.0, 0.5, 2.0]])
def test_rotation_error_is_the_rotation_taking_r_to_r_des(theta):
    rng = np.random.default_rng(0)
    r = rotvec_matrix(rng.normal(size=3))
    theta = np.asarray(theta)
    r_des = rotvec_matrix(theta) @ r  # world-frame rotation θ applied to R
    np.testing.assert_allclose(rotation_error(r_des, r), theta, atol=1e-12)
    np.testing.assert_allclose(rotation_error(r, r_des), -theta, atol=1e-12)
    np.testing.assert_allclose(rotation_error(r, r), np.zeros(3), atol=1e-15)


def _refs(truth) -> StepInput:
    return reference(stance=("left", "right"),
                     torso_rot=rotvec_matrix(THETA) @ truth.torso_rot())


def test_target_is_pd_on_the_torso_orientation(truth, make_ctx):
    q, v = perturbed_state(truth, seed=5)
    truth.set(q, v)
    ctx = make_ctx(q, v, _refs(truth))
    cols, a, b = TorsoOrientationTask(**GAINS).residual(ctx)
    jac_r = truth.torso_jac()[3:6]
    omega = jac_r @ v  # world frame
    jdv = truth.jdot_v(lambda: truth.torso_jac()[3:6], q, v)
    assert cols == ctx.layout.qdd
    np.testing.assert_allclose(a, jac_r, atol=1e-12)
    np.testing.assert_allclose(b, GAINS["kp"] * THETA - GAINS["kd"] * omega - jdv,
                               rtol=0, atol=1e-6)


def test_gains_scale_their_terms(truth, make_ctx):
    q, v = perturbed_state(truth, seed=6)
    truth.set(q, v)
    omega = truth.torso_jac()[3:6] @ v
    ctx = make_ctx(q, v, _refs(truth))
    base = TorsoOrientationTask(**GAINS).residual(ctx)[2]
    b_kp = TorsoOrientationTask(kp=2 * GAINS["kp"], kd=GAINS["kd"]).residual(ctx)[2]
    b_kd = TorsoOrientationTask(kp=GAINS["kp"], kd=2 * GAINS["kd"]).residual(ctx)[2]
    np.testing.assert_allclose(b_kp - base, GAINS["kp"] * THETA, atol=1e-9)
    np.testing.assert_allclose(b_kd - base, -GAINS["kd"] * omega, atol=1e-9)


def test_feedback_turns_the_torso_toward_its_target(truth, make_ctx):
    q, _ = perturbed_state(truth, seed=7)
    v = np.zeros(truth.nv)
    truth.set(q, v)
    step = _refs(truth)
    _, a, b = TorsoOrientationTask(**GAINS).residual(make_ctx(q, v, step))
    qdd = np.linalg.lstsq(a, b, rcond=None)[0]
    dt = 0.05
    q1 = q.copy()
    mujoco.mj_integratePos(truth.m, q1, 0.5 * dt * qdd, dt)
    truth.set(q1, v)
    err = np.linalg.norm(rotvec_of(step[0].torso_rot @ truth.torso_rot().T))
    truth.set(q, v)
    assert err < 0.9 * np.linalg.norm(THETA)
