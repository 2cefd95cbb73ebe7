"""Footstep plans: where and when each foot is on the ground.

Conventions
-----------
World frame: z up, x forward; feet are ``"left"`` (at +y when standing) and ``"right"``.
A *foothold* is the pose of the sole centre (the centre of the bottom face of the sole box)
on the ground: position (x, y, z) [m] and yaw [rad].  The sole rectangle (the support
polygon of one foot, :class:`FootGeometry`) is centred on the foothold, ``length`` along the
foot's x axis and ``width`` along its y axis.

Times [s]: the plan runs over [t_start, t_end].  Both feet stand on their initial footholds
at t_start.  Step k swings foot ``side`` over the half-open interval
[t_liftoff, t_touchdown): the foot is in contact for t < t_liftoff and again from
t_touchdown on (on the step's target foothold).  Before t_start and after t_end the
contact state of t_start / t_end is held.  Double-support durations (t_start to the first
lift-off, each touchdown to the next lift-off, the last touchdown to t_end) must be
positive, and the swing sides alternate.

Step length (generators :func:`straight_plan`, :func:`curved_plan`) follows Kurtz's
``valkyrie_drake`` walking pattern generator: ``step_length`` is the distance a swinging
foot travels in a full step, so in steady walking one foot lands ``step_length / 2`` ahead
of the other.  The first step is a half step (the swing foot lands ``step_length / 2``
ahead of the stance foot) and the last step brings the feet together side by side; both
travel ``step_length / 2``.  ``n_steps`` counts all steps including these two.

JSON schema (:func:`save_plan` / :func:`load_plan`, :meth:`FootstepPlan.to_dict`)
-----------------------------------------------------------------------------------
::

    {
      "format": "anchorwbc.footstep_plan",
      "version": 1,
      "t_start": 0.0,                       # s
      "t_end": 19.0,                        # s, end of the final double support
      "geometry": {"length": 0.27, "width": 0.16},               # m (optional)
      "limits": {"max_step_length": 1.0, "min_clearance": 0.02},  # m (optional)
      "initial": {
        "left":  {"position": [0.0,  0.138, 0.0], "yaw": 0.0},   # m, rad
        "right": {"position": [0.0, -0.138, 0.0], "yaw": 0.0}
      },
      "steps": [                            # in time order, alternating sides
        {"side": "right", "t_liftoff": 1.0, "t_touchdown": 2.0,
         "position": [0.25, -0.138, 0.0], "yaw": 0.0},
        ...
      ]
    }
"""

from __future__ import annotations

import json
import math
from bisect import bisect_right
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import ConvexHull

from anchorwbc.constants import SIDES, Side

FORMAT_NAME = "anchorwbc.footstep_plan"
FORMAT_VERSION = 1

FloatArray = NDArray[np.float64]


def other_side(side: Side) -> Side:
    """The opposite foot."""
    return "right" if side == "left" else "left"


def rotation_2d(yaw: float) -> FloatArray:
    """(2, 2) rotation matrix of a yaw angle [rad]."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


def wrap_angle(angle: float) -> float:
    """Angle wrapped to [-pi, pi) [rad]."""
    return float((angle + math.pi) % (2.0 * math.pi) - math.pi)


# --------------------------------------------------------------------------------------
# Geometry
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class FootGeometry:
    """Sole rectangle of one foot, centred on the foothold [m]."""

    length: float = 0.27  # along the foot's x axis
    width: float = 0.16  # along the foot's y axis

    def __post_init__(self) -> None:
        if not (self.length > 0.0 and self.width > 0.0):
            raise ValueError(
                f"foot geometry must have positive length and width, got "
                f"length={self.length} m, width={self.width} m"
            )

    def corners(self) -> FloatArray:
        """(4, 2) sole corners in the foot frame [m], counter-clockwise seen from above."""
        hl, hw = 0.5 * self.length, 0.5 * self.width
        return np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]])

    def polygon(self, position: ArrayLike, yaw: float) -> FloatArray:
        """(4, 2) sole corners in the world ground plane [m], CCW, for a foothold pose."""
        xy = np.asarray(position, dtype=float)[:2]
        return self.corners() @ rotation_2d(yaw).T + xy


@dataclass(frozen=True)
class StepLimits:
    """Kinematic limits checked by :class:`FootstepPlan` [m]."""

    max_step_length: float = 1.0  # horizontal distance travelled by a swinging foot
    # Lateral gap between the soles, measured in each stance foot's frame: every corner of
    # the left sole must lie at y >= width/2 + min_clearance in the right foot's frame
    # (and symmetrically), so the feet never cross or overlap.
    min_clearance: float = 0.02

    def __post_init__(self) -> None:
        if not self.max_step_length > 0.0:
            raise ValueError(f"max_step_length must be positive, got {self.max_step_length} m")
        if not math.isfinite(self.min_clearance):
            raise ValueError(f"min_clearance must be finite, got {self.min_clearance} m")


def convex_hull(points: ArrayLike) -> FloatArray:
    """(M, 2) vertices of the convex hull of 2-D points, counter-clockwise [m]."""
    pts = np.asarray(points, dtype=float)
    hull = ConvexHull(pts)
    return pts[hull.vertices]  # scipy orders 2-D hull vertices counter-clockwise


def polygon_margin(points: ArrayLike, polygon: ArrayLike) -> FloatArray:
    """Signed distance [m] of points (N, 2) to the boundary of a convex CCW polygon (M, 2).

    Positive inside (distance to the nearest edge), negative outside (minus the Euclidean
    distance to the polygon).  Vectorised over points.
    """
    pts = np.atleast_2d(np.asarray(points, dtype=float))
    poly = np.asarray(polygon, dtype=float)
    a = poly
    b = np.roll(poly, -1, axis=0)
    edge = b - a  # (M, 2)
    length = np.linalg.norm(edge, axis=1)
    normal_in = np.stack([-edge[:, 1], edge[:, 0]], axis=1) / length[:, None]  # left of edge
    rel = pts[:, None, :] - a[None, :, :]  # (N, M, 2)
    signed = np.einsum("nmk,mk->nm", rel, normal_in)
    inside_dist = signed.min(axis=1)
    s = np.clip(np.einsum("nmk,mk->nm", rel, edge) / length**2, 0.0, 1.0)
    closest = a[None] + s[..., None] * edge[None]
    outside_dist = np.linalg.norm(pts[:, None, :] - closest, axis=2).min(axis=1)
    return np.where(inside_dist >= 0.0, inside_dist, -outside_dist)


# --------------------------------------------------------------------------------------
# Plan data types
# --------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Foothold:
    """A foot's pose on the ground during one stance interval.

    ``position`` (3,) [m] and ``yaw`` [rad] of the sole centre; the foot is in contact over
    [t_touchdown, t_liftoff) [s].  The initial footholds have t_touchdown = t_start of the
    plan and the final ones t_liftoff = inf.  Footholds given to :class:`Step` /
    :class:`FootstepPlan` may leave the times at their defaults: the plan fills them in.
    """

    side: Side
    position: FloatArray
    yaw: float = 0.0
    t_touchdown: float = -math.inf
    t_liftoff: float = math.inf

    def __post_init__(self) -> None:
        if self.side not in SIDES:
            raise ValueError(f"foot side must be 'left' or 'right', got {self.side!r}")
        pos = np.array(self.position, dtype=float).reshape(-1)
        if pos.shape != (3,) or not np.all(np.isfinite(pos)):
            raise ValueError(f"foothold position must be 3 finite numbers, got {self.position}")
        if not math.isfinite(self.yaw):
            raise ValueError(f"foothold yaw must be finite, got {self.yaw}")
        pos.setflags(write=False)
        object.__setattr__(self, "position", pos)
        object.__setattr__(self, "yaw", float(self.yaw))

    def polygon(self, geometry: FootGeometry) -> FloatArray:
        """(4, 2) CCW sole corners in the world ground plane [m]."""
        return geometry.polygon(self.position, self.yaw)


@dataclass(frozen=True, eq=False)
class Step:
    """One step: foot ``side`` swings over [t_liftoff, t_touchdown) [s] onto ``target``.

    Inside a :class:`FootstepPlan`, ``start`` is the foothold the foot leaves and both
    footholds carry their stance times.
    """

    side: Side
    t_liftoff: float
    t_touchdown: float
    target: Foothold
    start: Foothold | None = None

    @property
    def swing_duration(self) -> float:
        """Single-support duration of this step [s]."""
        return self.t_touchdown - self.t_liftoff


@dataclass(frozen=True)
class ContactPhase:
    """An interval [t_begin, t_end) [s] with a constant set of feet in contact."""

    t_begin: float
    t_end: float
    stance: frozenset[Side]
    step_index: int | None  # the swinging step in single support, else None
    polygon: FloatArray  # (M, 2) CCW convex support polygon [m]


@dataclass(frozen=True, eq=False)
class FootstepPlan:
    """Initial footholds of both feet plus a time-ordered sequence of steps.

    Construction validates the plan (raises ``ValueError`` with the reason) and fills in
    the stance times of every foothold.  See the module docstring for time conventions.
    """

    initial_left: Foothold
    initial_right: Foothold
    steps: tuple[Step, ...]
    t_end: float
    t_start: float = 0.0
    geometry: FootGeometry = field(default_factory=FootGeometry)
    limits: StepLimits = field(default_factory=StepLimits)
    _footholds: dict[Side, tuple[Foothold, ...]] = field(init=False, repr=False)
    _phases: tuple[ContactPhase, ...] = field(init=False, repr=False)
    # Sorted event times [s] as tuples of floats, for bisect lookups (cheaper per call
    # than np.searchsorted on small arrays).
    _liftoffs: tuple[float, ...] = field(init=False, repr=False)
    _touchdowns: tuple[float, ...] = field(init=False, repr=False)
    _side_touchdowns: dict[Side, tuple[float, ...]] = field(init=False, repr=False)
    _phase_starts: tuple[float, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        steps = tuple(self.steps)
        _check_initial(self.initial_left, self.initial_right)
        _check_times(steps, self.t_start, self.t_end)
        _check_alternation(steps)
        steps, footholds = _attach_times(self.initial_left, self.initial_right, steps,
                                         self.t_start)
        object.__setattr__(self, "steps", steps)
        object.__setattr__(self, "initial_left", footholds["left"][0])
        object.__setattr__(self, "initial_right", footholds["right"][0])
        object.__setattr__(self, "_footholds", footholds)
        _check_step_lengths(steps, self.limits)
        _check_crossing(self, self.limits)
        object.__setattr__(self, "_liftoffs", tuple(float(s.t_liftoff) for s in steps))
        object.__setattr__(self, "_touchdowns", tuple(float(s.t_touchdown) for s in steps))
        object.__setattr__(self, "_side_touchdowns", {
            side: tuple(float(f.t_touchdown) for f in footholds[side]) for side in SIDES})
        phases = _build_phases(self)
        object.__setattr__(self, "_phases", phases)
        object.__setattr__(self, "_phase_starts", tuple(float(p.t_begin) for p in phases))

    # ---------------------------------------------------------------- construction
    @classmethod
    def from_poses(
        cls,
        left: tuple[ArrayLike, float],
        right: tuple[ArrayLike, float],
        steps: Sequence[tuple[Side, float, float, ArrayLike, float]],
        t_end: float,
        t_start: float = 0.0,
        geometry: FootGeometry | None = None,
        limits: StepLimits | None = None,
    ) -> FootstepPlan:
        """Build from plain data: ``left``/``right`` = (position, yaw); each step is
        (side, t_liftoff, t_touchdown, target position, target yaw)."""
        return cls(
            initial_left=Foothold("left", np.asarray(left[0], dtype=float), float(left[1])),
            initial_right=Foothold("right", np.asarray(right[0], dtype=float), float(right[1])),
            steps=tuple(
                Step(side, float(t_lo), float(t_td),
                     Foothold(side, np.asarray(pos, dtype=float), float(yaw)))
                for side, t_lo, t_td, pos, yaw in steps
            ),
            t_end=float(t_end),
            t_start=float(t_start),
            geometry=geometry or FootGeometry(),
            limits=limits or StepLimits(),
        )

    # ---------------------------------------------------------------- basic queries
    @property
    def n_steps(self) -> int:
        return len(self.steps)

    @property
    def duration(self) -> float:
        """t_end - t_start [s]."""
        return self.t_end - self.t_start

    @property
    def phases(self) -> tuple[ContactPhase, ...]:
        """Contact phases covering [t_start, t_end) in time order."""
        return self._phases

    def footholds(self, side: Side) -> tuple[Foothold, ...]:
        """All footholds of one foot in time order, with stance times."""
        return self._footholds[side]

    def final_footholds(self) -> dict[Side, Foothold]:
        return {side: self._footholds[side][-1] for side in SIDES}

    def swing_step_index(self, t: float) -> int | None:
        """Index of the step whose swing interval [t_liftoff, t_touchdown) contains t."""
        k = bisect_right(self._liftoffs, t) - 1
        if k >= 0 and t < self._touchdowns[k]:
            return k
        return None

    def contacts(self, t: float) -> frozenset[Side]:
        """Feet in contact at time t [s]."""
        k = self.swing_step_index(t)
        if k is None:
            return frozenset(SIDES)
        return frozenset((other_side(self.steps[k].side),))

    def foothold_at(self, side: Side, t: float) -> Foothold:
        """The foothold of ``side`` most recently touched down at time t (during a swing:
        the foothold being left)."""
        k = max(bisect_right(self._side_touchdowns[side], t) - 1, 0)
        return self._footholds[side][k]

    def stance_footholds(self, t: float) -> dict[Side, Foothold]:
        """Footholds of the feet in contact at time t."""
        return {side: self.foothold_at(side, t) for side in SIDES if side in self.contacts(t)}

    def support_polygon(self, t: float) -> FloatArray:
        """(M, 2) CCW convex support polygon at time t [m]: the stance sole in single
        support, the convex hull of both soles in double support."""
        return self.phase_at(t).polygon

    def phase_at(self, t: float) -> ContactPhase:
        """The contact phase containing t (clamped to the first/last phase)."""
        starts = self._phase_starts
        k = min(max(bisect_right(starts, t) - 1, 0), len(starts) - 1)
        return self._phases[k]

    # ---------------------------------------------------------------- serialisation
    def to_dict(self) -> dict[str, Any]:
        """Plain-data form following the JSON schema of the module docstring."""

        def pose(f: Foothold) -> dict[str, Any]:
            return {"position": [float(x) for x in f.position], "yaw": f.yaw}

        return {
            "format": FORMAT_NAME,
            "version": FORMAT_VERSION,
            "t_start": self.t_start,
            "t_end": self.t_end,
            "geometry": {"length": self.geometry.length, "width": self.geometry.width},
            "limits": {"max_step_length": self.limits.max_step_length,
                       "min_clearance": self.limits.min_clearance},
            "initial": {"left": pose(self.initial_left), "right": pose(self.initial_right)},
            "steps": [
                {"side": s.side, "t_liftoff": s.t_liftoff, "t_touchdown": s.t_touchdown,
                 **pose(s.target)}
                for s in self.steps
            ],
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> FootstepPlan:
        """Inverse of :meth:`to_dict`; raises ``ValueError`` (one line, naming what is wrong)
        on a malformed document."""
        if not isinstance(data, dict):
            raise ValueError(f"a footstep plan is a JSON object with 'initial', 'steps' and "
                             f"'t_end', got a {type(data).__name__}")
        if data.get("format", FORMAT_NAME) != FORMAT_NAME:
            raise ValueError(f"not a footstep plan: format={data.get('format')!r}")
        if data.get("version", FORMAT_VERSION) != FORMAT_VERSION:
            raise ValueError(f"unsupported footstep plan version {data.get('version')!r} "
                             f"(this is version {FORMAT_VERSION})")
        try:
            return _plan_from_document(cls, data)
        except KeyError as err:
            raise ValueError(f"malformed footstep plan: missing key {err}") from None
        except (TypeError, AttributeError, IndexError, OverflowError) as err:
            raise ValueError(f"malformed footstep plan: {err}") from None


def _number(value: Any, what: str) -> float:
    """A JSON number (not a string, not a bool)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"malformed footstep plan: {what} must be a number, got {value!r}")
    return float(value)


def _position(value: Any, what: str) -> list[float]:
    if not isinstance(value, list | tuple) or len(value) != 3:
        raise ValueError(f"malformed footstep plan: {what} must be a list of 3 numbers, "
                         f"got {value!r}")
    return [_number(x, what) for x in value]


def _pose(entry: Any, what: str) -> tuple[list[float], float]:
    if not isinstance(entry, dict):
        raise ValueError(f"malformed footstep plan: {what} must be an object with 'position' "
                         f"(and 'yaw'), got {entry!r}")
    return (_position(entry["position"], f"{what}.position"),
            _number(entry.get("yaw", 0.0), f"{what}.yaw"))


def _plan_from_document(cls: type[FootstepPlan], data: dict[str, Any]) -> FootstepPlan:
    init = data["initial"]
    if not isinstance(init, dict):
        raise ValueError("malformed footstep plan: 'initial' must be an object with 'left' and "
                         "'right'")
    raw_steps = data["steps"]
    if not isinstance(raw_steps, list):
        raise ValueError(f"malformed footstep plan: 'steps' must be a list, got {raw_steps!r}")
    steps = []
    for k, s in enumerate(raw_steps):
        if not isinstance(s, dict):
            raise ValueError(f"malformed footstep plan: steps[{k}] must be an object, got {s!r}")
        position, yaw = _pose(s, f"steps[{k}]")
        steps.append((s["side"], _number(s["t_liftoff"], f"steps[{k}].t_liftoff"),
                      _number(s["t_touchdown"], f"steps[{k}].t_touchdown"), position, yaw))
    geometry, limits = data.get("geometry", {}), data.get("limits", {})
    for name, value in (("geometry", geometry), ("limits", limits)):
        if not isinstance(value, dict):
            raise ValueError(f"malformed footstep plan: '{name}' must be an object")
    return cls.from_poses(
        left=_pose(init["left"], "initial.left"),
        right=_pose(init["right"], "initial.right"),
        steps=steps,
        t_end=_number(data["t_end"], "t_end"),
        t_start=_number(data.get("t_start", 0.0), "t_start"),
        geometry=FootGeometry(**{k: _number(v, f"geometry.{k}") for k, v in geometry.items()}),
        limits=StepLimits(**{k: _number(v, f"limits.{k}") for k, v in limits.items()}),
    )


def save_plan(plan: FootstepPlan, path: str | Path) -> None:
    """Write a plan to a JSON file (schema in the module docstring)."""
    Path(path).write_text(json.dumps(plan.to_dict(), indent=2) + "\n")


def load_plan(path: str | Path) -> FootstepPlan:
    """Read and validate a plan from a JSON file; ``ValueError`` (one line naming the file)
    for a missing, unreadable or malformed file or an invalid plan."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ValueError(f"plan {path}: no such file") from None
    except IsADirectoryError:
        raise ValueError(f"plan {path}: is a directory, not a JSON file") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ValueError(f"plan {path}: cannot read ({err})") from None
    try:
        data = json.loads(text)
    except (json.JSONDecodeError, RecursionError) as err:
        raise ValueError(f"plan {path}: not valid JSON ({err})") from None
    try:
        return FootstepPlan.from_dict(data)
    except ValueError as err:
        raise ValueError(f"plan {path}: {err}") from None


# --------------------------------------------------------------------------------------
# Validation and derived data (used by FootstepPlan.__post_init__)
# --------------------------------------------------------------------------------------


def _check_initial(left: Foothold, right: Foothold) -> None:
    if left.side != "left" or right.side != "right":
        raise ValueError(
            f"initial footholds must be (left, right), got ({left.side}, {right.side})"
        )


def _check_times(steps: tuple[Step, ...], t_start: float, t_end: float) -> None:
    if not (math.isfinite(t_start) and math.isfinite(t_end)):
        raise ValueError(f"plan times must be finite, got t_start={t_start}, t_end={t_end}")
    prev_end, prev_name = t_start, "t_start"
    for k, s in enumerate(steps):
        if s.side not in SIDES:
            raise ValueError(f"step {k}: side must be 'left' or 'right', got {s.side!r}")
        if s.target.side != s.side:
            raise ValueError(f"step {k}: target foothold side {s.target.side!r} != {s.side!r}")
        if not (math.isfinite(s.t_liftoff) and math.isfinite(s.t_touchdown)):
            raise ValueError(f"step {k}: times must be finite")
        if not s.t_liftoff > prev_end:
            raise ValueError(
                f"step {k}: double-support duration must be positive: lift-off at "
                f"{s.t_liftoff} s is not after {prev_name} = {prev_end} s"
            )
        if not s.t_touchdown > s.t_liftoff:
            raise ValueError(
                f"step {k}: single-support (swing) duration must be positive: touchdown "
                f"{s.t_touchdown} s is not after lift-off {s.t_liftoff} s"
            )
        prev_end, prev_name = s.t_touchdown, f"the touchdown of step {k}"
    if not t_end > prev_end:
        raise ValueError(
            f"final double-support duration must be positive: t_end = {t_end} s is not "
            f"after {prev_name} = {prev_end} s"
        )


def _check_alternation(steps: tuple[Step, ...]) -> None:
    for k in range(1, len(steps)):
        if steps[k].side == steps[k - 1].side:
            raise ValueError(
                f"steps must alternate sides: steps {k - 1} and {k} both swing the "
                f"{steps[k].side} foot"
            )


def _attach_times(
    left: Foothold, right: Foothold, steps: tuple[Step, ...], t_start: float
) -> tuple[tuple[Step, ...], dict[Side, tuple[Foothold, ...]]]:
    """Fill in the stance times of every foothold and link each step to its footholds."""
    seq: dict[Side, list[Foothold]] = {
        "left": [replace(left, t_touchdown=t_start)],
        "right": [replace(right, t_touchdown=t_start)],
    }
    for k, s in enumerate(steps):
        given = s.target.t_touchdown
        if math.isfinite(given) and abs(given - s.t_touchdown) > 1e-12:
            raise ValueError(
                f"step {k}: target foothold t_touchdown {given} s != step touchdown "
                f"{s.t_touchdown} s"
            )
        seq[s.side][-1] = replace(seq[s.side][-1], t_liftoff=s.t_liftoff)
        seq[s.side].append(replace(s.target, t_touchdown=s.t_touchdown, t_liftoff=math.inf))
    footholds = {side: tuple(seq[side]) for side in SIDES}
    counters = {"left": 0, "right": 0}
    linked = []
    for s in steps:
        i = counters[s.side]
        linked.append(replace(s, start=footholds[s.side][i], target=footholds[s.side][i + 1]))
        counters[s.side] = i + 1
    return tuple(linked), footholds


def _check_step_lengths(steps: tuple[Step, ...], limits: StepLimits) -> None:
    for k, s in enumerate(steps):
        assert s.start is not None
        length = float(np.linalg.norm(s.target.position[:2] - s.start.position[:2]))
        if length > limits.max_step_length:
            raise ValueError(
                f"step {k} ({s.side}): step length {length:.3f} m exceeds the maximum "
                f"{limits.max_step_length:.3f} m"
            )


def _double_support_pairs(plan: FootstepPlan) -> list[tuple[str, Foothold, Foothold]]:
    """(label, left, right) for every configuration with both feet on the ground."""
    current = {"left": plan.initial_left, "right": plan.initial_right}
    pairs = [("initial stance", current["left"], current["right"])]
    for k, s in enumerate(plan.steps):
        current[s.side] = s.target
        pairs.append((f"step {k} ({s.side})", current["left"], current["right"]))
    return pairs


def _lateral_offsets(
    geometry: FootGeometry, feet: list[Foothold], frames: list[Foothold]
) -> FloatArray:
    """(K, 4) y coordinates of the soles ``feet`` in the foot frames ``frames`` [m]."""
    corners = np.stack([f.polygon(geometry) for f in feet])  # (K, 4, 2)
    origin = np.stack([f.position[:2] for f in frames])  # (K, 2)
    yaw = np.array([f.yaw for f in frames])
    rel = corners - origin[:, None, :]
    return -np.sin(yaw)[:, None] * rel[..., 0] + np.cos(yaw)[:, None] * rel[..., 1]


def _check_crossing(plan: FootstepPlan, limits: StepLimits) -> None:
    """Left sole at +y of the right sole (in each stance frame) by >= min_clearance."""
    pairs = _double_support_pairs(plan)
    lefts = [p[1] for p in pairs]
    rights = [p[2] for p in pairs]
    bound = 0.5 * plan.geometry.width + limits.min_clearance
    gap_left = _lateral_offsets(plan.geometry, lefts, rights).min(axis=1) - bound
    gap_right = -_lateral_offsets(plan.geometry, rights, lefts).max(axis=1) - bound
    gap = np.minimum(gap_left, gap_right)
    bad = np.flatnonzero(gap < -1e-12)
    if bad.size:
        k = int(bad[0])
        raise ValueError(
            f"feet cross or are too close at {pairs[k][0]}: the lateral gap between the soles "
            f"in the stance foot frame is {gap[k] + limits.min_clearance:.3f} m, below the "
            f"minimum clearance {limits.min_clearance:.3f} m (the left foot must stay at +y "
            f"of the right foot)"
        )


def _build_phases(plan: FootstepPlan) -> tuple[ContactPhase, ...]:
    geometry = plan.geometry
    both = frozenset(SIDES)
    phases: list[ContactPhase] = []
    t_prev = plan.t_start
    current = {"left": plan.initial_left, "right": plan.initial_right}

    def hull() -> FloatArray:
        return convex_hull(np.vstack([current[s].polygon(geometry) for s in SIDES]))

    for k, s in enumerate(plan.steps):
        phases.append(ContactPhase(t_prev, s.t_liftoff, both, None, hull()))
        stance = other_side(s.side)
        phases.append(ContactPhase(s.t_liftoff, s.t_touchdown, frozenset((stance,)), k,
                                   current[stance].polygon(geometry)))
        current[s.side] = s.target
        t_prev = s.t_touchdown
    phases.append(ContactPhase(t_prev, plan.t_end, both, None, hull()))
    return tuple(phases)


# --------------------------------------------------------------------------------------
# Generators
# --------------------------------------------------------------------------------------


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
