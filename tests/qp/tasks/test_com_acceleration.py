"""CoM acceleration task of the standard QP (22): m ẍ_com = Σ f + m g, so the term is
‖Σ f / m − (ẍ_des − g)‖² with g = MuJoCo's gravity (0, 0, −9.81)."""

from __future__ import annotations

import numpy as np
import pytest
from mujoco_truth import perturbed_state, reference, term_value

from anchorwbc.qp.tasks import ComAccelerationTask

ACC_DES = np.array([0.4, -0.3, 0.2])  # m/s²


@pytest.mark.parametrize("stance", [("left", "right"), ("right",)])
def test_map_and_target(truth, make_ctx, stance):
    q, v = perturbed_state(truth, seed=17)
    f = np.random.default_rng(18).normal(0.0, 80.0, 12 * len(stance))
    ctx = make_ctx(q, v, reference(stance=stance, com_acc_des=ACC_DES))
    cols, a, b = ComAccelerationTask().residual(ctx)
    assert cols == ctx.layout.f
    np.testing.assert_allclose(a @ f, f.reshape(-1, 3).sum(axis=0) / truth.mass, rtol=1e-12)
    np.testing.assert_allclose(b, ACC_DES - truth.gravity, rtol=1e-12)


def test_standing_still_needs_the_weight_upward(truth, make_ctx):
    """ẍ_des = 0 is met by corner forces carrying m g upward, not downward."""
    q, v = perturbed_state(truth, seed=19)
    stance = ("left", "right")
    ctx = make_ctx(q, v, reference(stance=stance, com_acc_des=np.zeros(3)))
    term = ComAccelerationTask().residual(ctx)
    up = np.zeros(ctx.layout.n)
    up[ctx.layout.f] = np.tile([0.0, 0.0, truth.mass * -truth.gravity[2] / 8.0], 8)
    assert term_value(term, up) == pytest.approx(0.0, abs=1e-20)
    assert term_value(term, -up) == pytest.approx(4 * truth.gravity[2]**2, rel=1e-12)


def test_residual_is_the_com_acceleration_error_of_the_dynamics(truth, make_ctx):
    """A f − b equals ẍ_com − ẍ_des with ẍ_com of MuJoCo's forward dynamics under those
    corner forces and arbitrary joint torques (finite differences of J_com v)."""
    q, v = perturbed_state(truth, seed=20)
    stance = ("left", "right")
    rng = np.random.default_rng(21)
    f = rng.normal(0.0, 60.0, (2, 4, 3))
    f[..., 2] += 120.0
    tau = rng.normal(0.0, 30.0, truth.nu)
    qacc = truth.forward(q, v, tau, stance, f)
    com_acc = truth.rate(lambda: truth.com_jac() @ truth.d.qvel, q, v, qacc)
    _, a, b = ComAccelerationTask().residual(
        make_ctx(q, v, reference(stance=stance, com_acc_des=ACC_DES)))
    np.testing.assert_allclose(a @ f.reshape(-1) - b, com_acc - ACC_DES, rtol=0, atol=1e-5)


def test_inactive_without_target_or_contacts(truth, make_ctx):
    q, v = perturbed_state(truth, seed=22)
    task = ComAccelerationTask()
    assert task.residual(make_ctx(q, v, reference(stance=("left",)))) is None
    assert task.residual(make_ctx(q, v, reference(stance=(), com_acc_des=ACC_DES))) is None
