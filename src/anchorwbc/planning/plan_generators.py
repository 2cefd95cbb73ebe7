"""Footstep plan generators: walking along an arc (:func:`curved_plan`), straight
(:func:`straight_plan`) and standing (:func:`standing_plan`).

Step length (generators :func:`straight_plan`, :func:`curved_plan`) follows Kurtz's
``valkyrie_drake`` walking pattern generator: ``step_length`` is the distance a swinging
foot travels in a full step, so in steady walking one foot lands ``step_length / 2`` ahead
of the other.  The first step is a half step (the swing foot lands ``step_length / 2``
ahead of the stance foot) and the last step brings the feet together side by side; both
travel ``step_length / 2``.  ``n_steps`` counts all steps including these two.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from anchorwbc.constants import SIDES, Side
from anchorwbc.planning.foot_geometry import (
    FloatArray,
    FootGeometry,
    StepLimits,
    other_side,
    rotation_2d,
)
from anchorwbc.planning.footstep_plan import FootstepPlan


def _arc_points(arc: FloatArray, heading: FloatArray) -> FloatArray:
    """(K, 2) points at arc lengths ``arc`` along a path of constant curvature from the
    origin heading +x, whose heading at those points is ``heading`` [m, rad].

    Uses x = s sin(phi)/phi, y = s (1 - cos phi)/phi, written with np.sinc so that straight
    (phi = 0) and in-place turning (s = 0) are exact."""
    x = arc * np.sinc(heading / np.pi)
    y = arc * 0.5 * heading * np.sinc(heading / (2.0 * np.pi)) ** 2
    return np.stack([x, y], axis=1)


def curved_plan(
    yaw_per_step: float,
    n_steps: int = 8,
    step_length: float = 0.5,
    step_width: float = 0.276,
    single_support: float = 1.0,
    double_support: float = 1.0,
    initial_double_support: float = 1.0,
    final_double_support: float = 2.0,
    first_side: Side = "right",
    start_position: ArrayLike = (0.0, 0.0, 0.0),
    start_yaw: float = 0.0,
    t_start: float = 0.0,
    geometry: FootGeometry | None = None,
    limits: StepLimits | None = None,
) -> FootstepPlan:
    """Walking along an arc of constant curvature (constant turning rate).

    The feet are placed at +-``step_width``/2 [m] either side of a mid-line path that starts
    at ``start_position`` (midpoint of the initial footholds, on the ground) heading
    ``start_yaw`` [rad].  Step i (1-based) lands at arc length min(i, n-1) *
    ``step_length``/2 along the path with yaw ``start_yaw`` + min(i, n-1) *
    ``yaw_per_step`` [rad]: the first step is a half step and the last one brings the feet
    together side by side.  ``yaw_per_step`` > 0 turns left.  Durations [s]: the first
    lift-off is ``initial_double_support`` after ``t_start``; each step swings for
    ``single_support`` followed by ``double_support`` (the last by
    ``final_double_support``).  ``n_steps`` = 0 gives a standing plan; 1 is rejected.
    """
    if n_steps == 1 or n_steps < 0:
        raise ValueError(f"n_steps must be 0 or >= 2 (first half step + closing step), "
                         f"got {n_steps}")
    for name, value in (("single_support", single_support), ("double_support", double_support),
                        ("initial_double_support", initial_double_support),
                        ("final_double_support", final_double_support)):
        if not value > 0.0:
            raise ValueError(f"{name} must be positive, got {value} s")
    if first_side not in SIDES:
        raise ValueError(f"first_side must be 'left' or 'right', got {first_side!r}")
    origin = np.asarray(start_position, dtype=float).reshape(3)
    rot = rotation_2d(start_yaw)
    idx = np.minimum(np.arange(n_steps + 1), max(n_steps - 1, 0)).astype(float)
    heading = idx * yaw_per_step
    mid = _arc_points(idx * 0.5 * step_length, heading)  # path frame, (n+1, 2)
    lateral = np.stack([-np.sin(heading), np.cos(heading)], axis=1) * 0.5 * step_width

    def world(xy: FloatArray) -> list[float]:
        p = rot @ xy + origin[:2]
        return [float(p[0]), float(p[1]), float(origin[2])]

    yaw = start_yaw + heading
    t_lo = t_start + initial_double_support + np.arange(n_steps) * (
        single_support + double_support)
    steps = []
    side = first_side
    for i in range(1, n_steps + 1):
        sign = 1.0 if side == "left" else -1.0
        steps.append((side, float(t_lo[i - 1]), float(t_lo[i - 1] + single_support),
                      world(mid[i] + sign * lateral[i]), float(yaw[i])))
        side = other_side(side)
    t_last = t_lo[-1] + single_support if n_steps else t_start + initial_double_support
    return FootstepPlan.from_poses(
        left=(world(mid[0] + lateral[0]), float(yaw[0])),
        right=(world(mid[0] - lateral[0]), float(yaw[0])),
        steps=steps,
        t_end=float(t_last + final_double_support) if n_steps else float(t_last),
        t_start=t_start,
        geometry=geometry,
        limits=limits,
    )


def straight_plan(
    n_steps: int = 8,
    step_length: float = 0.5,
    step_width: float = 0.276,
    single_support: float = 1.0,
    double_support: float = 1.0,
    initial_double_support: float = 1.0,
    final_double_support: float = 2.0,
    first_side: Side = "right",
    start_position: ArrayLike = (0.0, 0.0, 0.0),
    start_yaw: float = 0.0,
    t_start: float = 0.0,
    geometry: FootGeometry | None = None,
    limits: StepLimits | None = None,
) -> FootstepPlan:
    """Straight walking along ``start_yaw``: :func:`curved_plan` with no turning.

    Defaults (8 steps of 0.5 m, width 0.276 m, 1.0 s single and double support) follow the
    walking experiments of Kurtz et al. (Sec. IV; ``valkyrie_drake``)."""
    return curved_plan(
        0.0, n_steps=n_steps, step_length=step_length, step_width=step_width,
        single_support=single_support, double_support=double_support,
        initial_double_support=initial_double_support,
        final_double_support=final_double_support, first_side=first_side,
        start_position=start_position, start_yaw=start_yaw, t_start=t_start,
        geometry=geometry, limits=limits,
    )


def standing_plan(
    duration: float,
    step_width: float = 0.276,
    start_position: ArrayLike = (0.0, 0.0, 0.0),
    start_yaw: float = 0.0,
    t_start: float = 0.0,
    geometry: FootGeometry | None = None,
) -> FootstepPlan:
    """Both feet side by side for ``duration`` [s] (no steps)."""
    return curved_plan(
        0.0, n_steps=0, step_width=step_width, initial_double_support=duration,
        start_position=start_position, start_yaw=start_yaw, t_start=t_start,
        geometry=geometry,
    )
