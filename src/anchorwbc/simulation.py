"""Closed-loop runs: world ↔ controller at their own rates, logged by a
:class:`~anchorwbc.recorder.Recorder`.

The world steps at its time step (default 1 kHz); the controller runs every
``round(control_dt / world_dt)`` world steps (default 200 Hz) and its torques are held in
between (zero-order hold).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from anchorwbc.controllers.base import Controller, ControlOutput, ControlReference
from anchorwbc.recorder import Recorder
from anchorwbc.robots.description import SIDES
from anchorwbc.robots.robot import Robot
from anchorwbc.world import RobotState, World
from anchorwbc.world.sensors import SensorSuite

ReferenceFn = Callable[[float, RobotState], ControlReference]


@dataclass(frozen=True)
class FallCriteria:
    """A run has fallen when the pelvis is below ``min_pelvis_height`` [m], the torso is
    tilted more than ``max_tilt`` [rad], a non-foot link touches the ground, or the
    simulation diverged (a non-finite state, an engine's solver failure).  The defaults are
    Valkyrie's; :meth:`for_robot` takes a robot's own."""

    min_pelvis_height: float = 0.55
    max_tilt: float = 1.0

    @classmethod
    def for_robot(cls, robot: Robot) -> FallCriteria:
        """The fall thresholds of ``robot``'s spec (:class:`~anchorwbc.robots.RobotDefaults`)."""
        return cls(robot.defaults.min_pelvis_height, robot.defaults.max_tilt)


def fall_reason(world: World, criteria: FallCriteria) -> str | None:
    """Why the world's robot counts as fallen now, or ``None``."""
    diverged = world.divergence()  # a non-finite state, an engine's solver failure
    if diverged is not None:
        return diverged
    if world.pelvis_position()[2] < criteria.min_pelvis_height:
        return "pelvis below height threshold"
    if np.arccos(_clip_unit(float(world.torso_up()[2]))) > criteria.max_tilt:
        return "torso tilt"
    others = world.non_foot_ground_contacts()
    if others:
        return f"link on ground: {others[0]}"
    return None


def _clip_unit(x: float) -> float:
    """``x`` clipped to [-1, 1] (``np.clip``'s value, NaN kept, without its per-call cost)."""
    return min(max(x, -1.0), 1.0)


@dataclass
class RunResult:
    recorder: Recorder
    fell: bool
    fall_reason: str | None
    fall_time: float | None
    qp_failures: int
    world: World | None = None
    interrupted: bool = False  # Ctrl-C ended the run early (what ran is recorded)


def run_closed_loop(
    world: World,
    controller: Controller,
    reference: ReferenceFn,
    seconds: float,
    recorder: Recorder | None = None,
    criteria: FallCriteria | None = None,
    stop_on_fall: bool = True,
    on_step: Callable[[float, ControlOutput], None] | None = None,
    estimator: Callable | None = None,
    stop_when: Callable[[World], bool] | None = None,
    observer: Callable[[World], None] | None = None,
    sensors: SensorSuite | None = None,
) -> RunResult:
    """Run ``seconds`` of closed-loop control from the world's current state.

    The controller sees ``estimator(state)`` (default: the true state); the reference
    (planner) sees the true state's contact flags.  A sensor-based estimator
    (``estimator.uses_sensors``, :mod:`anchorwbc.estimation.fusion`) instead reads the
    world's sensors (``sensors``, default :class:`~anchorwbc.world.sensors.SensorSuite` of the
    world's ``config.sensors``) once per control period, and the controller *and* the
    reference see only its estimate; the true state is then read after the sensors, for the
    log alone (columns ``est_q``, ``est_v``, ``true_q``, ``true_v``, ``left_sensed``, ...).
    ``stop_when(world)`` ends the run early (e.g. a success condition); ``observer(world)``
    is called after every control period (video capture, viewer sync).  A
    ``KeyboardInterrupt`` (Ctrl-C) ends the run after the last completed control period,
    with ``interrupted`` set.

    Raises:
        ValueError: ``seconds`` is not finite or shorter than one control period."""
    recorder = Recorder() if recorder is None else recorder
    criteria = criteria or FallCriteria.for_robot(world.robot)
    substeps = max(1, int(round(controller.control_dt / world.timestep)))
    sensing = bool(getattr(estimator, "uses_sensors", False))
    if sensing:
        sensors = SensorSuite(world) if sensors is None else sensors
        state = estimator.start(controller.model, sensors.read(), sensors.start_pose())
    else:
        estimate = estimator or (lambda s: s)
        state = estimate(world.state())
    controller.reset(state.q, state.v, state.t)
    period = substeps * world.timestep
    if not np.isfinite(seconds) or seconds < period * (1.0 - 1e-9):
        raise ValueError(f"the run's duration {seconds:g} s is shorter than one control period "
                         f"({period:g} s)" if np.isfinite(seconds) else
                         f"the run's duration must be finite, got {seconds}")
    n_steps = int(round(seconds / period))
    loop = _Loop()
    try:
        for i in range(n_steps):
            if sensing:  # sensors first (step 0: the start's); the truth below is only logged
                seen = estimator(sensors.read()) if i else state
                ref = reference(seen.t, seen)
                state = world.state()
            else:
                state = world.state()
                ref = reference(state.t, state)
                seen = estimate(state)
            t = seen.t  # the state's time (an estimate keeps the reading's time)
            out = controller.step(seen.q, seen.v, t, ref)
            loop.failures += int(out.fallback)
            _record(recorder, world, state, ref, out, seen if sensing else None)
            if on_step is not None:
                on_step(t, out)
            if not out.ok:
                loop.fall(f"controller failure: {out.status}", t)
                break
            world.step(out.tau, substeps)
            if observer is not None:
                observer(world)
            loop.reason = fall_reason(world, criteria)
            if loop.reason is not None:
                loop.fall(loop.reason, world.time)
                if stop_on_fall:
                    break
            if stop_when is not None and stop_when(world):
                break
    except KeyboardInterrupt:  # the recorder only counts complete rows
        loop.interrupted = True
    return RunResult(recorder, loop.fell, loop.reason, loop.fall_time, loop.failures, world,
                     loop.interrupted)


class _Loop:
    """Mutable outcome of the control loop (so that Ctrl-C keeps what happened)."""

    def __init__(self) -> None:
        self.fell, self.reason, self.fall_time = False, None, None
        self.failures, self.interrupted = 0, False

    def fall(self, reason: str, t: float) -> None:
        self.fell, self.reason, self.fall_time = True, reason, t


def _record(rec: Recorder, world: World, state: RobotState, ref: ControlReference,
            out: ControlOutput, seen: RobotState | None = None) -> None:
    """One row: every key of the controller's ``out.log`` as a column of its own, then the
    world's columns (:func:`world_columns`; a key of ``out.log`` equal to one of them is
    overridden by the world's) and the reference's and output's (:func:`controller_columns`),
    and the CoM error between them; with a sensor-based estimate ``seen``, also the
    estimated and true (q, v) and the sensed contacts."""
    columns = world_columns(world, state)
    sensed = {} if seen is None else {
        "est_q": seen.q, "est_v": seen.v, "true_q": state.q, "true_v": state.v,
        **{f"{s}_sensed": int(seen.feet[s].in_contact) for s in SIDES}}
    rec.append(**{**out.log, **columns, **controller_columns(ref, out),
                  "com_error": float(np.linalg.norm(columns["y1"] - ref.p_lip)), **sensed})


def world_columns(world: World, state: RobotState) -> dict:
    """The world's columns of a log row at ``state`` (:mod:`anchorwbc.recorder`): time, true
    CoM ``y1``, push, pelvis, and per sole its position, contact points, normal force and
    tilt."""
    soles = {s: world.sole_pose(s) for s in SIDES}
    contacts = state.feet
    return {
        "t": state.t, "y1": world.com(), "push": world.push_force(state.t),
        "pelvis": world.pelvis_position(),
        **{f"{s}_sole": soles[s][0] for s in SIDES},
        **{f"{s}_contacts": contacts[s].num_points for s in SIDES},
        **{f"{s}_normal": contacts[s].normal_force for s in SIDES},
        **{f"{s}_tilt": float(np.arccos(_clip_unit(float(soles[s][1][2, 2])))) for s in SIDES},
    }


def controller_columns(ref: ControlReference, out: ControlOutput) -> dict:
    """The reference's and the controller output's columns of a log row: template CoM
    ``y3``, torques, τᵀτ, solve time, QP status and the stance feet."""
    return {
        "y3": ref.p_lip, "tau": out.tau, "tau_sq": float(out.tau @ out.tau),
        "solve_time_us": out.solve_time_us, "qp_ok": int(not out.fallback),
        **{f"{s}_stance": int(s in ref.stance) for s in SIDES},
    }
