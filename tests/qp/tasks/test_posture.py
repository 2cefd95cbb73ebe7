"""Posture task: v̇_j = Kp (q_nom − q_j) − Kd v_j on the actuated joints, q_nom from the
description's nominal joint positions (looked up by joint name in MuJoCo's model)."""

from __future__ import annotations

import numpy as np
from mujoco_truth import perturbed_state, reference

from anchorwbc.qp.tasks import PostureTask

GAINS = {"kp": 43.0, "kd": 11.0}  # not the defaults


def test_target_is_pd_toward_the_nominal_posture(truth, make_ctx):
    q, v = perturbed_state(truth, seed=8, q_scale=0.1)
    ctx = make_ctx(q, v, reference(stance=("left", "right")))
    cols, a, b = PostureTask(**GAINS).residual(ctx)
    assert a is None  # identity on the joint accelerations
    assert (cols.start, cols.stop) == (ctx.layout.qdd.start + 6, ctx.layout.qdd.stop)
    q_err = truth.q_nominal[7:] - q[7:]
    np.testing.assert_allclose(b, GAINS["kp"] * q_err - GAINS["kd"] * v[6:], atol=1e-12)


def test_at_rest_the_target_points_back_to_the_nominal_posture(truth, make_ctx):
    q, _ = perturbed_state(truth, seed=9, q_scale=0.1)
    v = np.zeros(truth.nv)
    ctx = make_ctx(q, v, reference(stance=("left", "right")))
    _, _, b = PostureTask(**GAINS).residual(ctx)
    q_err = truth.q_nominal[7:] - q[7:]
    assert np.all(np.sign(b) == np.sign(q_err))
    # a short motion with that acceleration reduces every joint's error
    dt = 0.05
    q1 = q[7:] + 0.5 * dt**2 * b
    assert np.all(np.abs(truth.q_nominal[7:] - q1) < np.abs(q_err))


def test_gains_scale_their_terms(truth, make_ctx):
    q, v = perturbed_state(truth, seed=10, q_scale=0.1)
    ctx = make_ctx(q, v, reference(stance=("left",)))
    base = PostureTask(**GAINS).residual(ctx)[2]
    b_kp = PostureTask(kp=3 * GAINS["kp"], kd=GAINS["kd"]).residual(ctx)[2]
    b_kd = PostureTask(kp=GAINS["kp"], kd=3 * GAINS["kd"]).residual(ctx)[2]
    np.testing.assert_allclose(b_kp - base, 2 * GAINS["kp"] * (truth.q_nominal[7:] - q[7:]),
                               atol=1e-10)
    np.testing.assert_allclose(b_kd - base, -2 * GAINS["kd"] * v[6:], atol=1e-10)
