"""Swing-foot trajectories: boundary conditions, apex, derivatives, clamping."""

from __future__ import annotations

import math

import numpy as np
import pytest

from anchorwbc.planning.footsteps import straight_plan
from anchorwbc.planning.swing import SwingTrajectory, min_jerk

START = np.array([0.0, -0.138, 0.0])
END = np.array([0.5, -0.10, 0.08])  # step up 8 cm


@pytest.fixture()
def traj():
    return SwingTrajectory(START, END, t_liftoff=1.0, t_touchdown=2.0, start_yaw=0.1,
                           end_yaw=0.4, apex_height=0.10)


def test_boundary_conditions(traj):
    s0, s1 = traj.sample(1.0), traj.sample(2.0)
    np.testing.assert_allclose(s0.pos, START, atol=1e-15)
    np.testing.assert_allclose(s1.pos, END, atol=1e-15)
    for s in (s0, s1):
        np.testing.assert_allclose(s.vel, 0.0, atol=1e-15)
        np.testing.assert_allclose(s.acc, 0.0, atol=1e-15)
        assert s.yaw_rate == 0.0 and s.yaw_acc == 0.0
    assert s0.yaw == pytest.approx(0.1) and s1.yaw == pytest.approx(0.4)


def test_apex_at_mid_swing_without_overshoot(traj):
    mid = traj.sample(1.5)
    assert traj.apex_z == pytest.approx(0.18)  # higher end (0.08) + 0.10
    assert mid.pos[2] == pytest.approx(0.18)
    assert mid.vel[2] == pytest.approx(0.0, abs=1e-15)
    assert mid.acc[2] == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(mid.pos[:2], 0.5 * (START[:2] + END[:2]))
    z = np.array([traj.sample(t).pos[2] for t in np.linspace(1.0, 2.0, 2001)])
    assert z.max() <= 0.18 + 1e-15
    assert z.min() >= 0.0 - 1e-15
    assert np.all(np.diff(z[:1001]) >= -1e-15) and np.all(np.diff(z[1000:]) <= 1e-15)


def test_derivatives_are_consistent(traj):
    h = 1e-6
    for t in np.linspace(1.01, 1.99, 23):
        a, b, c = traj.sample(t - h), traj.sample(t), traj.sample(t + h)
        np.testing.assert_allclose((c.pos - a.pos) / (2 * h), b.vel, atol=1e-6)
        np.testing.assert_allclose((c.vel - a.vel) / (2 * h), b.acc, atol=1e-4)
        assert (c.yaw - a.yaw) / (2 * h) == pytest.approx(b.yaw_rate, abs=1e-6)
        assert (c.yaw_rate - a.yaw_rate) / (2 * h) == pytest.approx(b.yaw_acc, abs=1e-4)


def test_clamped_outside_swing(traj):
    before, after = traj.sample(0.0), traj.sample(10.0)
    np.testing.assert_array_equal(before.pos, START)
    np.testing.assert_array_equal(after.pos, END)
    np.testing.assert_array_equal(before.vel, 0.0)
    np.testing.assert_array_equal(after.acc, 0.0)
    assert traj.progress(0.0) == 0.0 and traj.progress(10.0) == 1.0


def test_yaw_takes_the_short_way_round():
    traj = SwingTrajectory(START, END, 0.0, 1.0, start_yaw=3.0, end_yaw=-3.0)
    end = traj.sample(1.0)
    assert end.yaw == pytest.approx(2.0 * math.pi - 3.0)  # = -3.0 + 2 pi
    assert traj.sample(0.5).yaw == pytest.approx(math.pi)


def test_min_jerk_profile():
    assert min_jerk(0.0) == (0.0, 0.0, 0.0)
    assert min_jerk(1.0) == (1.0, 0.0, 0.0)
    s, ds, dds = min_jerk(0.5)
    assert s == pytest.approx(0.5) and ds == pytest.approx(1.875) and dds == 0.0


def test_from_step_and_flat_apex():
    plan = straight_plan()
    step = plan.steps[1]
    traj = SwingTrajectory.from_step(step, apex_height=0.07)
    assert traj.apex_z == pytest.approx(0.07)
    np.testing.assert_allclose(traj.sample(step.t_liftoff).pos, step.start.position)
    np.testing.assert_allclose(traj.sample(step.t_touchdown).pos, step.target.position)
    # x velocity peaks at mid-swing at 15/8 * distance / duration
    assert traj.sample(0.5 * (step.t_liftoff + step.t_touchdown)).vel[0] == pytest.approx(
        1.875 * 0.5 / 1.0)


def test_invalid_swing():
    with pytest.raises(ValueError, match="duration"):
        SwingTrajectory(START, END, 1.0, 1.0)
    with pytest.raises(ValueError, match="apex_height"):
        SwingTrajectory(START, END, 1.0, 2.0, apex_height=-0.1)
    with pytest.raises(ValueError, match="3-vector"):
        SwingTrajectory(START[:2], END, 1.0, 2.0)
