"""Centroidal angular momentum task: k̇_des = −K k_G, with k̇_G linear in the corner forces
by the moment map Σ (p_c − x_com) × f_c.

The map is checked three ways: against the cross products at MuJoCo's corner points and CoM,
and against the rate of MuJoCo's own centroidal angular momentum (subtree_angmom) along
the forward dynamics with those forces (and arbitrary joint torques) applied."""

from __future__ import annotations

import numpy as np
import pytest
from mujoco_truth import perturbed_state, reference

from anchorwbc.qp.tasks import AngularMomentumTask

GAIN = 7.0  # K [1/s], not the default
STANCES = [("left", "right"), ("right",), ("left",)]


def _forces(rng, stance) -> np.ndarray:
    f = rng.normal(0.0, 60.0, (len(stance), 4, 3))
    f[..., 2] += 300.0
    return f


@pytest.mark.parametrize("stance", STANCES)
def test_force_map_is_the_moment_about_the_com(truth, make_ctx, stance):
    q, v = perturbed_state(truth, seed=11)
    rng = np.random.default_rng(12)
    f = _forces(rng, stance)
    ctx = make_ctx(q, v, reference(stance=stance))
    cols, a, _ = AngularMomentumTask(gain=GAIN).residual(ctx)
    assert cols == ctx.layout.f
    truth.set(q, v)
    com = truth.com()
    moment = sum(np.cross(p - com, fc) for side, fs in zip(stance, f, strict=True)
                 for p, fc in zip(truth.corner_points(side), fs, strict=True))
    np.testing.assert_allclose(a @ f.reshape(-1), moment, rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("stance", STANCES[:2])
def test_force_map_is_the_rate_of_the_centroidal_momentum(truth, make_ctx, stance):
    """k̇_G of MuJoCo's forward dynamics with the corner forces and any joint torques
    equals the task's A f (joint torques and gravity exert no moment about the CoM)."""
    q, v = perturbed_state(truth, seed=13)
    rng = np.random.default_rng(14)
    f = _forces(rng, stance)
    tau = rng.normal(0.0, 30.0, truth.nu)
    qacc = truth.forward(q, v, tau, stance, f)
    k_dot = truth.rate(truth.angular_momentum, q, v, qacc)
    _, a, _ = AngularMomentumTask(gain=GAIN).residual(make_ctx(q, v, reference(stance)))
    np.testing.assert_allclose(a @ f.reshape(-1), k_dot, rtol=0,
                               atol=1e-5 * np.abs(k_dot).max())


def test_target_damps_the_angular_momentum(truth, make_ctx):
    q, v = perturbed_state(truth, seed=15, v_scale=0.5)
    truth.set(q, v)
    k = truth.angular_momentum()
    assert np.linalg.norm(k) > 1.0  # a state with real angular momentum
    ctx = make_ctx(q, v, reference(stance=("left", "right")))
    _, _, b = AngularMomentumTask(gain=GAIN).residual(ctx)
    np.testing.assert_allclose(b, -GAIN * k, rtol=1e-10, atol=1e-10)
    assert b @ k < 0  # k̇ = b decreases ‖k‖
    _, _, b2 = AngularMomentumTask(gain=2 * GAIN).residual(ctx)
    np.testing.assert_allclose(b2, 2 * b, rtol=1e-12)


def test_inactive_without_contacts(truth, make_ctx):
    q, v = perturbed_state(truth, seed=16)
    assert AngularMomentumTask().residual(make_ctx(q, v, reference(stance=()))) is None
