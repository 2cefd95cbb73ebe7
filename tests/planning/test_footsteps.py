"""Footstep plans: generators, validation, contact queries, support polygons, JSON."""

from __future__ import annotations

import math

import numpy as np
import pytest

from anchorwbc.planning.footsteps import (
    FootGeometry,
    Foothold,
    FootstepPlan,
    Step,
    StepLimits,
    convex_hull,
    curved_plan,
    load_plan,
    polygon_margin,
    save_plan,
    standing_plan,
    straight_plan,
)

LEFT0 = ([0.0, 0.138, 0.0], 0.0)
RIGHT0 = ([0.0, -0.138, 0.0], 0.0)


def shoelace(poly: np.ndarray) -> float:
    """Signed area (positive for CCW)."""
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def test_straight_plan_default_footholds_and_times():
    plan = straight_plan()
    assert plan.n_steps == 8
    sides = [s.side for s in plan.steps]
    assert sides == ["right", "left"] * 4
    x = np.array([s.target.position[0] for s in plan.steps])
    np.testing.assert_allclose(x, [0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 1.75])
    y = np.array([s.target.position[1] for s in plan.steps])
    np.testing.assert_allclose(y, [-0.138, 0.138] * 4)
    travel = [np.linalg.norm(s.target.position - s.start.position) for s in plan.steps]
    np.testing.assert_allclose(travel, [0.25] + [0.5] * 6 + [0.25])  # half first/last
    np.testing.assert_allclose([s.t_liftoff for s in plan.steps], np.arange(8) * 2.0 + 1.0)
    np.testing.assert_allclose([s.t_touchdown for s in plan.steps], np.arange(8) * 2.0 + 2.0)
    assert plan.t_start == 0.0 and plan.t_end == pytest.approx(18.0)
    final = plan.final_footholds()
    np.testing.assert_allclose(final["left"].position - final["right"].position,
                               [0.0, 0.276, 0.0], atol=1e-12)  # side by side


def test_footholds_carry_stance_times():
    plan = straight_plan(n_steps=4, single_support=0.8, double_support=0.2)
    right = plan.footholds("right")
    assert right[0].t_touchdown == 0.0 and right[0].t_liftoff == pytest.approx(1.0)
    assert right[1].t_touchdown == pytest.approx(1.8) and right[1].t_liftoff == pytest.approx(3.0)
    assert math.isinf(right[-1].t_liftoff)
    step = plan.steps[2]
    assert step.start is right[1] and step.target is right[2]
    assert step.swing_duration == pytest.approx(0.8)


def test_curved_plan_keeps_constant_turning_radius():
    dyaw, length, width = 0.1, 0.5, 0.276
    plan = curved_plan(dyaw, n_steps=8, step_length=length, step_width=width)
    yaws = [s.target.yaw for s in plan.steps]
    np.testing.assert_allclose(yaws, [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.7], atol=1e-12)
    radius = 0.5 * length / dyaw  # mid-line radius [m] about the centre (0, R)
    centre = np.array([0.0, radius])
    for s in plan.steps:
        r = np.linalg.norm(s.target.position[:2] - centre)
        expected = radius - 0.5 * width if s.side == "left" else radius + 0.5 * width
        assert r == pytest.approx(expected, abs=1e-12)
    final = plan.final_footholds()
    lateral = np.array([-math.sin(0.7), math.cos(0.7)]) * width
    np.testing.assert_allclose(final["left"].position[:2] - final["right"].position[:2],
                               lateral, atol=1e-12)


def test_curved_plan_zero_turn_equals_straight_and_start_pose():
    a = curved_plan(0.0, start_position=(1.0, 2.0, 0.05), start_yaw=math.pi / 2)
    b = straight_plan(start_position=(1.0, 2.0, 0.05), start_yaw=math.pi / 2)
    assert a.to_dict() == b.to_dict()
    first = a.steps[0].target  # right foot, half a step along +y from (1, 2)
    np.testing.assert_allclose(first.position, [1.0 + 0.138, 2.25, 0.05], atol=1e-12)


def test_contacts_and_support_polygons():
    plan = straight_plan()
    assert plan.contacts(0.5) == {"left", "right"}
    assert plan.contacts(1.0) == {"left"}  # swing starts at lift-off
    assert plan.contacts(1.999) == {"left"}
    assert plan.contacts(2.0) == {"left", "right"}  # loaded from touchdown on
    assert plan.contacts(3.5) == {"right"}
    assert plan.contacts(-1.0) == plan.contacts(100.0) == {"left", "right"}
    geom = FootGeometry()
    single = plan.support_polygon(1.5)
    assert single.shape == (4, 2)
    assert shoelace(single) == pytest.approx(geom.length * geom.width)
    np.testing.assert_allclose(single.mean(axis=0), [0.0, 0.138], atol=1e-12)
    standing = plan.support_polygon(0.5)
    assert shoelace(standing) == pytest.approx(0.27 * (0.276 + 0.16))
    staggered = plan.support_polygon(2.5)  # right 0.25 m ahead of left
    # Hull of two 0.27 x 0.16 soles offset by (0.25, -0.276): rectangle area minus the two
    # corner triangles cut off by the diagonal edges.
    box = (0.27 + 0.25) * (0.276 + 0.16)
    assert shoelace(staggered) == pytest.approx(box - 0.25 * 0.276, abs=1e-12)
    soles = np.vstack([f.polygon(geom) for f in plan.stance_footholds(2.5).values()])
    assert polygon_margin(soles, staggered).min() > -1e-12


def test_phases_cover_the_plan():
    plan = straight_plan(n_steps=2)
    phases = plan.phases
    assert [len(p.stance) for p in phases] == [2, 1, 2, 1, 2]
    assert phases[0].t_begin == plan.t_start and phases[-1].t_end == plan.t_end
    for a, b in zip(phases[:-1], phases[1:], strict=True):
        assert a.t_end == b.t_begin
    assert [p.step_index for p in phases] == [None, 0, None, 1, None]


def test_polygon_margin_signed_distance():
    square = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
    pts = np.array([[0.0, 0.0], [0.5, 0.2], [2.0, 0.0], [2.0, 2.0], [1.0, 0.0]])
    np.testing.assert_allclose(polygon_margin(pts, square),
                               [1.0, 0.5, -1.0, -math.sqrt(2.0), 0.0], atol=1e-12)
    hull = convex_hull(np.vstack([square, [[0.0, 0.0]]]))
    assert len(hull) == 4 and shoelace(hull) == pytest.approx(4.0)


def test_standing_plan():
    plan = standing_plan(3.0)
    assert plan.n_steps == 0 and plan.t_end == 3.0
    assert plan.contacts(1.0) == {"left", "right"}


# ------------------------------------------------------------------------- validation


def make(steps, t_end=5.0, **kw):
    return FootstepPlan.from_poses(LEFT0, RIGHT0, steps, t_end=t_end, **kw)


def test_valid_hand_made_plan():
    plan = make([("right", 1.0, 2.0, [0.2, -0.138, 0.0], 0.0),
                 ("left", 2.5, 3.5, [0.2, 0.138, 0.0], 0.0)])
    assert plan.n_steps == 2


@pytest.mark.parametrize(
    ("steps", "t_end", "match"),
    [
        ([("right", 1.0, 0.5, [0.2, -0.138, 0.0], 0.0)], 5.0, "single-support"),
        ([("right", 1.0, 1.0, [0.2, -0.138, 0.0], 0.0)], 5.0, "single-support"),
        ([("right", -0.5, 1.0, [0.2, -0.138, 0.0], 0.0)], 5.0, "double-support"),
        ([("right", 1.0, 2.0, [0.2, -0.138, 0.0], 0.0),
          ("left", 1.5, 3.0, [0.2, 0.138, 0.0], 0.0)], 5.0, "double-support"),
        ([("right", 1.0, 2.0, [0.2, -0.138, 0.0], 0.0)], 2.0, "final double-support"),
        ([("right", 1.0, 2.0, [0.2, -0.138, 0.0], 0.0),
          ("right", 2.5, 3.0, [0.4, -0.138, 0.0], 0.0)], 5.0, "alternate"),
        ([("right", 1.0, 2.0, [1.2, -0.138, 0.0], 0.0)], 5.0, "step length"),
        ([("right", 1.0, 2.0, [0.0, 0.4, 0.0], 0.0)], 5.0, "cross"),  # right lands at +y
        ([("left", 1.0, 2.0, [0.2, -0.05, 0.0], 0.0)], 5.0, "cross"),  # soles overlap
        ([("right", 1.0, 2.0, [0.2, -0.138, 0.0], 0.0)], math.inf, "finite"),
    ],
)
def test_invalid_plans_raise(steps, t_end, match):
    with pytest.raises(ValueError, match=match):
        make(steps, t_end=t_end)


def test_crossing_initial_stance_and_clearance_limit():
    with pytest.raises(ValueError, match="initial stance"):
        FootstepPlan.from_poses(RIGHT0, LEFT0, [], t_end=1.0)  # left foot at -y
    gap = 0.276 - 0.16  # 0.116 m between the soles
    make([], limits=StepLimits(min_clearance=gap - 1e-6))
    with pytest.raises(ValueError, match="minimum clearance 0.120"):
        make([], limits=StepLimits(min_clearance=0.12))


def test_generator_rejects_bad_durations():
    with pytest.raises(ValueError, match="single_support must be positive"):
        straight_plan(single_support=-1.0)
    with pytest.raises(ValueError, match="double_support must be positive"):
        straight_plan(double_support=0.0)
    with pytest.raises(ValueError, match="n_steps"):
        straight_plan(n_steps=1)
    with pytest.raises(ValueError, match="cross"):
        straight_plan(step_width=0.1)
    with pytest.raises(ValueError, match="positive length"):
        FootGeometry(length=-0.27)


def test_inconsistent_target_raises():
    target = Foothold("left", np.array([0.2, -0.138, 0.0]))
    with pytest.raises(ValueError, match="target foothold side"):
        FootstepPlan(Foothold("left", np.array(LEFT0[0])), Foothold("right", np.array(RIGHT0[0])),
                     (Step("right", 1.0, 2.0, target),), t_end=3.0)


# ------------------------------------------------------------------------- JSON


def test_json_round_trip(tmp_path):
    plan = curved_plan(-0.08, n_steps=6, step_length=0.4, single_support=0.8,
                       double_support=0.2, first_side="left",
                       geometry=FootGeometry(0.25, 0.15),
                       limits=StepLimits(max_step_length=0.9, min_clearance=0.01))
    path = tmp_path / "plan.json"
    save_plan(plan, path)
    loaded = load_plan(path)
    assert loaded.to_dict() == plan.to_dict()
    assert loaded.geometry == FootGeometry(0.25, 0.15)
    for a, b in zip(plan.steps, loaded.steps, strict=True):
        assert a.side == b.side and a.t_liftoff == b.t_liftoff
        np.testing.assert_array_equal(a.target.position, b.target.position)
        assert a.target.yaw == b.target.yaw


def test_json_malformed(tmp_path):
    path = tmp_path / "bad.json"
    path.write_text('{"format": "anchorwbc.footstep_plan", "version": 1, "steps": []}')
    with pytest.raises(ValueError, match="malformed"):
        load_plan(path)
    path.write_text('{"format": "something.else"}')
    with pytest.raises(ValueError, match="not a footstep plan"):
        load_plan(path)
