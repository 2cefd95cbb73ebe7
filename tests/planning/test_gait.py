"""Gait phase machine: contact sets, swing samples, load weights, early touchdown."""

from __future__ import annotations

import numpy as np
import pytest

from anchorwbc.planning.footsteps import straight_plan
from anchorwbc.planning.gait import GaitSchedule
from anchorwbc.planning.swing import SwingTrajectory


@pytest.fixture(scope="module")
def plan():
    return straight_plan()  # right swings over [1,2), left [3,4), ..., left [15,16); end 18


def expected_stance(t: float) -> set[str]:
    """Contact sets of the default plan, written out independently."""
    if 1.0 <= t < 16.0 and (t - 1.0) % 2.0 < 1.0:
        k = int((t - 1.0) // 2.0)
        return {"left"} if k % 2 == 0 else {"right"}
    return {"left", "right"}


def test_contact_sets_over_the_plan(plan):
    gait = GaitSchedule(plan)
    times = np.arange(-0.5, 19.0, 0.05)
    for t in times:
        ph = gait.phase(float(t))
        assert set(ph.stance) == expected_stance(float(t)), t
        assert ph.mode == ("single" if len(ph.stance) == 1 else "double")
        assert set(ph.footholds) == set(ph.stance)
        if ph.mode == "single":
            assert ph.swing is not None and ph.swing not in ph.stance
            assert ph.swing_sample is not None
            assert 0.0 <= ph.swing_progress <= 1.0
        else:
            assert ph.swing is None and ph.swing_sample is None
    # exact boundaries: lift-off starts the swing, touchdown ends it
    assert gait.phase(1.0).stance == {"left"}
    assert gait.phase(2.0).stance == {"left", "right"}
    assert gait.phase(15.0).stance == {"right"}
    assert gait.phase(16.0).stance == {"left", "right"}


def test_swing_sample_and_stance_footholds(plan):
    gait = GaitSchedule(plan, apex_height=0.12)
    ph = gait.phase(3.5)  # left swings from (0, .138) to (0.5, .138), right stands at 0.25
    assert ph.swing == "left" and ph.step_index == 1
    ref = SwingTrajectory.from_step(plan.steps[1], apex_height=0.12).sample(3.5)
    np.testing.assert_allclose(ph.swing_sample.pos, ref.pos)
    np.testing.assert_allclose(ph.swing_sample.pos, [0.25, 0.138, 0.12], atol=1e-12)
    np.testing.assert_allclose(ph.footholds["right"].position, [0.25, -0.138, 0.0])
    assert ph.swing_progress == pytest.approx(0.5)


def test_contact_weights_ramp(plan):
    gait = GaitSchedule(plan, blend_time=0.05)
    w = gait.phase(0.0).contact_weight
    assert w == {"left": 1.0, "right": 1.0}  # initial stance fully loaded
    assert gait.phase(0.99).contact_weight["right"] == pytest.approx(0.2)  # lifts at 1.0
    assert gait.phase(0.95).contact_weight["right"] == pytest.approx(1.0)
    assert gait.phase(1.5).contact_weight == {"left": 1.0, "right": 0.0}
    assert gait.phase(2.0).contact_weight["right"] == pytest.approx(0.0)  # just landed
    assert gait.phase(2.025).contact_weight["right"] == pytest.approx(0.5)
    assert gait.phase(2.06).contact_weight["right"] == pytest.approx(1.0)
    assert gait.phase(2.98).contact_weight["left"] == pytest.approx(0.4)
    assert gait.phase(18.0).contact_weight == {"left": 1.0, "right": 1.0}
    for t in np.arange(0.0, 18.0, 0.01):
        assert all(0.0 <= x <= 1.0 for x in gait.phase(float(t)).contact_weight.values())


def test_short_double_support_ramps_overlap():
    plan = straight_plan(step_length=0.4, single_support=0.8, double_support=0.06)
    gait = GaitSchedule(plan, blend_time=0.05)
    t_td = plan.steps[0].t_touchdown  # right lands, left lifts 0.06 s later
    w = gait.phase(t_td + 0.03).contact_weight
    assert w["right"] == pytest.approx(0.6) and w["left"] == pytest.approx(0.6)


def test_done_and_end(plan):
    gait = GaitSchedule(plan)
    assert gait.t_end == 18.0 and gait.t_start == 0.0
    assert not gait.done(17.99) and gait.done(18.0)


def test_early_touchdown(plan):
    off = GaitSchedule(plan)
    assert not off.report_contact(1.8, "right", True)  # disabled by default
    gait = GaitSchedule(plan, early_touchdown=True)
    assert not gait.report_contact(1.3, "right", True)  # before 50 % of the swing
    assert not gait.report_contact(1.7, "left", True)  # the stance foot
    assert not gait.report_contact(1.7, "right", False)
    landed = np.array([0.22, -0.14, 0.005])
    assert gait.report_contact(1.7, "right", True, position=landed, yaw=0.02)
    assert not gait.report_contact(1.75, "right", True)  # already recorded
    (event,) = gait.touchdowns
    assert event.step_index == 0 and event.t == 1.7 and event.t_planned == 2.0
    np.testing.assert_array_equal(event.position, landed)
    assert gait.phase(1.69).stance == {"left"}  # history unchanged
    ph = gait.phase(1.72)
    assert ph.mode == "double" and ph.swing is None and ph.step_index == 0
    np.testing.assert_array_equal(ph.footholds["right"].position, landed)
    assert ph.footholds["right"].t_touchdown == 1.7
    assert ph.contact_weight["right"] == pytest.approx(0.4)  # ramps from the actual time
    assert gait.phase(2.5).footholds["right"].yaw == 0.02
    # the next right swing (step 2, lifts at 5.0) starts from the actual pose
    np.testing.assert_allclose(gait.phase(5.0).swing_sample.pos, landed)
    np.testing.assert_allclose(gait.phase(6.0).footholds["right"].position,
                               plan.steps[2].target.position)
    gait.reset()
    assert gait.touchdowns == () and gait.phase(1.72).stance == {"left"}


def test_early_touchdown_default_position(plan):
    gait = GaitSchedule(plan, early_touchdown=True, early_touchdown_after=0.8)
    assert not gait.report_contact(1.75, "right", True)
    assert gait.report_contact(1.85, "right", True)
    desired = GaitSchedule(plan).phase(1.85).swing_sample.pos
    np.testing.assert_allclose(gait.touchdowns[0].position, desired)


def test_invalid_schedule(plan):
    with pytest.raises(ValueError, match="blend_time"):
        GaitSchedule(plan, blend_time=-0.1)
    with pytest.raises(ValueError, match="early_touchdown_after"):
        GaitSchedule(plan, early_touchdown_after=1.5)


def _uncached_state(gait: GaitSchedule, t: float):
    """(step index, swing, stance, footholds) from the uncached lookups."""
    k, swing = gait.swinging(t)
    stance = tuple(s for s in ("left", "right") if s != swing)
    return k, swing, stance, tuple(gait.foothold(s, t) for s in stance)


def test_cached_segments_match_the_uncached_lookups(plan):
    """Segments hold over [t_begin, t_end) and agree with the direct lookups, also at
    the event times themselves and after an early touchdown changes the schedule."""
    gait = GaitSchedule(plan, early_touchdown=True)
    events = [s.t_liftoff for s in plan.steps] + [s.t_touchdown for s in plan.steps]
    times = sorted([*np.arange(-0.5, 19.0, 0.01).tolist(), *events,
                    *(np.nextafter(e, -np.inf) for e in events)])

    def check() -> None:
        for t in times:
            seg = gait.segment(t)
            assert seg.contains(t)
            k, swing, stance, holds = _uncached_state(gait, t)
            assert (seg.step_index, seg.swing, seg.stance) == (k, swing, stance), t
            assert all(a is b for a, b in zip(seg.footholds, holds, strict=True)), t
            assert (seg.swing_trajectory is None) == (swing is None)
            assert gait.contact_weights(t) == gait.phase(t).contact_weight
            for edge in (seg.t_begin, np.nextafter(seg.t_end, -np.inf)):
                if np.isfinite(edge):
                    assert _uncached_state(gait, edge)[:3] == (k, swing, stance), (t, edge)

    check()
    assert gait.report_contact(1.7, "right", True, position=[0.24, -0.14, 0.0], yaw=0.01)
    seg = gait.segment(1.8)
    assert seg.swing is None and seg.t_begin == 1.7  # the touchdown starts a new segment
    assert gait.segment(5.5).swing_trajectory.start[0] == 0.24  # next right swing
    check()
