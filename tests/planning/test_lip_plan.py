"""LIP CoM plan (eq. 2) by ZMP preview control: dynamics, consistency, margins, rest."""

from __future__ import annotations

import numpy as np
import pytest

from anchorwbc.planning.footsteps import standing_plan, straight_plan
from anchorwbc.planning.lip_plan import (
    PreviewController,
    integrate_jerk,
    plan_lip,
    zmp_margin,
    zmp_margins,
    zmp_reference,
)

FAST = dict(step_length=0.4, single_support=0.8, double_support=0.2)


@pytest.fixture(scope="module")
def default_case():
    steps = straight_plan()  # 8 x 0.5 m, width 0.276 m, 1.0 s single / 1.0 s double
    return steps, plan_lip(steps, height=1.0)


@pytest.fixture(scope="module")
def fast_case():
    steps = straight_plan(**FAST)
    return steps, plan_lip(steps, height=1.0)


@pytest.mark.parametrize("case", ["default_case", "fast_case"])
def test_lip_dynamics_hold_with_reported_zmp(case, request):
    _, lip = request.getfixturevalue(case)
    # eq. (2): p̈_xy = (g/h)(p_xy − zmp), relative to the largest acceleration
    res = lip.a[:, :2] - (9.81 / 1.0) * (lip.p[:, :2] - lip.zmp)
    assert np.abs(res).max() / np.abs(lip.a[:, :2]).max() < 1e-9
    assert lip.dynamics_residual() < 1e-9
    np.testing.assert_array_equal(lip.p[:, 2], 1.0)
    np.testing.assert_array_equal(lip.v[:, 2], 0.0)
    np.testing.assert_array_equal(lip.a[:, 2], 0.0)


@pytest.mark.parametrize("case", ["default_case", "fast_case"])
def test_samples_are_exact_jerk_integrals(case, request):
    _, lip = request.getfixturevalue(case)
    assert lip.integration_residual() < 1e-9
    dt = lip.dt
    # Independent check: trapezoid-free exact relations over each interval.
    j = lip.jerk[:-1]
    np.testing.assert_allclose(lip.a[1:, :2], lip.a[:-1, :2] + j * dt, atol=1e-9)
    np.testing.assert_allclose(
        lip.v[1:, :2], lip.v[:-1, :2] + lip.a[:-1, :2] * dt + j * dt**2 / 2, atol=1e-12)
    np.testing.assert_allclose(
        lip.p[1:, :2],
        lip.p[:-1, :2] + lip.v[:-1, :2] * dt + lip.a[:-1, :2] * dt**2 / 2 + j * dt**3 / 6,
        atol=1e-12)


def test_sample_between_grid_points_is_differentiable(default_case):
    _, lip = default_case
    h = 1e-4
    for t in np.linspace(0.3, 17.7, 37) + 0.0017:
        p_m, v_m, a_m = lip.sample(t - h)
        p_p, v_p, a_p = lip.sample(t + h)
        _, v, a = lip.sample(t)
        np.testing.assert_allclose((p_p - p_m) / (2 * h), v, atol=1e-6)
        np.testing.assert_allclose((v_p - v_m) / (2 * h), a, atol=1e-5)
    k = 1234
    p, v, a = lip.sample(lip.t[k])
    np.testing.assert_allclose(p, lip.p[k], atol=1e-14)
    np.testing.assert_allclose(v, lip.v[k], atol=1e-14)
    np.testing.assert_allclose(a, lip.a[k], atol=1e-14)


@pytest.mark.parametrize("case", ["default_case", "fast_case"])
def test_starts_and_ends_at_rest(case, request):
    steps, lip = request.getfixturevalue(case)
    np.testing.assert_array_equal(lip.p[0], [0.0, 0.0, 1.0])  # feet midpoint, height h
    np.testing.assert_array_equal(lip.v[0], 0.0)
    np.testing.assert_array_equal(lip.a[0], 0.0)
    final = steps.final_footholds()
    mid = 0.5 * (final["left"].position[:2] + final["right"].position[:2])
    np.testing.assert_allclose(lip.p[-1, :2], mid, atol=1e-9)
    assert np.abs(lip.v[-1]).max() < 1e-9 and np.abs(lip.a[-1]).max() < 1e-9
    # clamped before the start, final state held after the end
    p, v, a = lip.sample(lip.t_start - 1.0)
    np.testing.assert_array_equal(p, lip.p[0])
    p, v, a = lip.sample(lip.t_end + 5.0)
    np.testing.assert_array_equal(p, lip.p[-1])
    np.testing.assert_array_equal(v, lip.v[-1])
    assert lip.t_end == pytest.approx(steps.t_end)


def test_zmp_inside_support_polygon_default_gait(default_case):
    steps, lip = default_case
    margin = zmp_margin(lip, steps)
    assert margin > 0.05  # measured 0.078 m (foot half-width 0.08 m)
    assert zmp_margin(lip, steps, reference=True) == pytest.approx(0.08, abs=1e-9)
    assert np.abs(lip.zmp - lip.zmp_ref).max() < 0.03


def test_zmp_inside_support_polygon_fast_gait(fast_case):
    steps, lip = fast_case
    assert zmp_margin(lip, steps) > 0.05  # measured 0.074 m
    assert np.abs(lip.zmp - lip.zmp_ref).max() < 0.03


@pytest.mark.parametrize("height", [0.95, 1.05])
def test_margin_over_experiment_heights(height):
    steps = straight_plan()
    lip = plan_lip(steps, height=height)
    assert zmp_margin(lip, steps) > 0.05
    assert lip.dynamics_residual() < 1e-9
    np.testing.assert_array_equal(lip.p[:, 2], height)


def test_margins_per_sample_follow_phases(default_case):
    steps, lip = default_case
    m = zmp_margins(lip, steps)
    assert m.shape == lip.t.shape
    in_single = (lip.t >= 1.0) & (lip.t < 2.0)
    # single support: the ZMP is close to the centre of the 0.16 m wide stance sole
    assert m[in_single].max() <= 0.08 + 1e-12
    assert m[in_single].min() > 0.07


def test_reference_zmp_knots(default_case):
    steps, lip = default_case
    ref = zmp_reference(steps)
    z = ref(np.array([0.0, 0.5, 1.0, 1.5, 2.5, 3.0, 17.0, 18.0]))
    np.testing.assert_allclose(z[0], [0.0, 0.0])
    np.testing.assert_allclose(z[1], [0.0, 0.0])  # held for half the initial DS
    np.testing.assert_allclose(z[2], [0.0, 0.138])  # on the left (stance) foot at lift-off
    np.testing.assert_allclose(z[3], [0.0, 0.138])
    np.testing.assert_allclose(z[4], [0.125, 0.0], atol=1e-12)  # halfway between feet
    np.testing.assert_allclose(z[5], [0.25, -0.138])
    np.testing.assert_allclose(z[6], [1.75, 0.0], atol=1e-12)  # final midpoint
    np.testing.assert_allclose(z[7], [1.75, 0.0], atol=1e-12)
    np.testing.assert_allclose(lip.zmp_ref, ref(lip.t))


def test_preview_gains_track_constant_reference_without_offset():
    ctrl = PreviewController.design(0.005, 1.0)
    assert ctrl.f.size == 320  # 1.6 s horizon
    assert ctrl.f.sum() == pytest.approx(ctrl.k[0], rel=1e-12)
    x0 = np.zeros((3, 1))
    x0[0] = 3.7
    states, jerks = ctrl.simulate(x0, np.full((400, 1), 3.7))
    assert np.abs(jerks).max() < 1e-9
    np.testing.assert_allclose(states[:, 0, 0], 3.7, atol=1e-12)


def test_translation_invariance():
    base = plan_lip(straight_plan(**FAST))
    moved = plan_lip(straight_plan(start_position=(100.0, -50.0, 0.3), **FAST))
    np.testing.assert_allclose(moved.p[:, :2] - [100.0, -50.0], base.p[:, :2], atol=1e-9)
    np.testing.assert_allclose(moved.p[:, 2], 1.3)  # h above the ground z
    assert moved.ground_z == pytest.approx(0.3)


def test_given_start_xy_and_standing():
    steps = standing_plan(4.0)
    lip = plan_lip(steps, height=0.95, start_xy=(0.03, -0.02))
    np.testing.assert_array_equal(lip.p[0, :2], [0.03, -0.02])
    assert np.abs(lip.v[0]).max() == 0.0
    np.testing.assert_allclose(lip.p[-1, :2], [0.0, 0.0], atol=1e-9)  # moves to midpoint
    assert np.abs(lip.v[-1]).max() < 1e-9
    still = plan_lip(standing_plan(2.0))
    np.testing.assert_array_equal(still.p[:, :2], 0.0)
    np.testing.assert_array_equal(still.jerk, 0.0)


def test_integrate_jerk_matches_recursion():
    rng = np.random.default_rng(3)
    jerks = rng.normal(size=(50, 2))
    x0 = rng.normal(size=(3, 2))
    dt = 0.01
    ctrl = PreviewController.design(dt, 1.0, preview_time=0.1)
    x = x0.copy()
    out = integrate_jerk(x0, jerks, dt)
    for i in range(50):
        x = ctrl.a @ x + np.outer(ctrl.b, jerks[i])
        np.testing.assert_allclose(out[i + 1], x, atol=1e-12)


def test_invalid_parameters():
    steps = straight_plan(n_steps=2)
    with pytest.raises(ValueError, match="height"):
        plan_lip(steps, height=0.0)
    with pytest.raises(ValueError, match="positive"):
        plan_lip(steps, dt=-0.005)
    with pytest.raises(ValueError, match="transfer_time"):
        plan_lip(steps, transfer_time=-1.0)


def test_plan_is_read_only_and_sample_lists_match(default_case):
    _, lip = default_case
    for arr in (lip.t, lip.p, lip.v, lip.a, lip.jerk, lip.zmp, lip.zmp_ref):
        assert not arr.flags.writeable
    with pytest.raises(ValueError):
        lip.p[0, 0] = 1.0
    for t in [-1.0, 0.0, 0.0023, 7.3331, lip.t_end - 1e-4, lip.t_end, 30.0]:
        p, v, a = lip.sample(t)
        lists = lip.sample_lists(t)
        for arr, values in zip((p, v, a), lists, strict=True):
            assert arr.shape == (3,) and arr.tolist() == values
