"""``anchorwbc robot``: a simulated robot as a process of its own, which the controller
reaches only through DDS messages.

The robot builds the tree's world with :func:`anchorwbc.world.make_world` and uses only the
:class:`~anchorwbc.world.World` protocol (so it runs in any engine).  Its life:

1. **standby** -- the world does not move; the initial state is published (``seq`` 0, mode
   standby) once per control period until a command answers it (or
   ``runtime.connect_timeout`` passes: exit 1);
2. **running** -- real time: the world steps one tick (``world.timestep``) at each absolute
   deadline (:class:`~anchorwbc.runtime.clock.Pacer`); at the start of every control
   period (``world.rate / control_rate`` ticks) the state is published; every tick the
   newest command goes through the motor model (:mod:`.motor`) and the watchdog checks
   that commands keep coming.  Between ticks the process waits on DDS, and in the spin
   before a tick it polls DDS, so a command's arrival is timed when it happens (one
   arriving while a tick is being computed is seen when that tick is done).  Lock-step
   (``runtime.lockstep``): no wall clock; the robot publishes the state of period j,
   waits for the command answering it, and steps the period -- the in-process loop's
   order, so the run equals it;
3. **end** -- on the controller's stop command, a fall (the in-process loop's criteria,
   checked after every period), a signal, ``runtime.end_after_damping`` after a watchdog
   trip, or (lock-step) a controller silent for ``runtime.lockstep_timeout``: a last state
   says why (``run_state``) and the robot writes its log.

The log (:mod:`anchorwbc.recorder`, one row per control period) has the true state's
columns of today's runs (:func:`anchorwbc.simulation.world_columns`) and ``seq``, ``tau``
(the command's τ_ff in force at the period's start, 0 in damping), ``tau_applied`` (the
motors' output then), ``cmd_seq``, ``cmd_state_seq`` and ``damping``.
"""

from __future__ import annotations

import json
import os
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from anchorwbc.config.tree import RunConfig, strict_json
from anchorwbc.recorder import Recorder
from anchorwbc.robots.variants import run_robots
from anchorwbc.runtime.clock import HotPath, Pacer, now_ns, setup_process
from anchorwbc.runtime.codec import StateEncoder
from anchorwbc.runtime.keeper import CpuKeeper, keeper_setting, start_keeper
from anchorwbc.runtime.messages import (
    CMD_STOP,
    ENDED,
    ENDED_DAMPING,
    ENDED_FELL,
    ENDED_LOST,
    ENDED_SIGNAL,
    ENDED_STOP,
    MODE_ACTIVE,
    MODE_DAMPING,
    MODE_STANDBY,
    RUNNING,
    LowCmd,
    LowState,
)
from anchorwbc.runtime.metrics import Histogram, Phases, rate_hz
from anchorwbc.runtime.motor import MotorModel, Watchdog
from anchorwbc.runtime.options import RuntimeConfig, RuntimeFailure
from anchorwbc.runtime.signals import StopSignal
from anchorwbc.runtime.transport import Endpoint, EndpointOwner, open_endpoint
from anchorwbc.runtime.wire import CommandReader, WireCommand
from anchorwbc.simulation import FallCriteria, fall_reason, world_columns
from anchorwbc.world import RobotState, make_world

_RING = 4096  # publication stamps kept, by state seq (command ages)
PROGRESS_EVERY_NS = 5_000_000_000  # wall time between progress lines

#: The phases of the robot's work, timed in order (:attr:`RobotStats.phases`) -- taking a
#: command that arrived (DDS take and decoding), publishing the state (encoding and DDS
#: write) and the log row (once per control period), the motor model, the world's step and
#: state read-out (every tick), and the end checks (fall criteria; lock-step: per period).
ROBOT_PHASES = ("receive", "publish", "motor", "record", "world", "checks")


@dataclass
class RobotStats:
    """What the robot counts and times while it runs."""

    command_age: Histogram = field(default_factory=Histogram)
    tick_lateness: Histogram = field(default_factory=Histogram)
    tick_work: Histogram = field(default_factory=Histogram)
    phases: Phases = field(default_factory=lambda: Phases(ROBOT_PHASES))
    received: int = 0
    gaps: int = 0
    stale: int = 0
    overruns: int = 0
    ticks: int = 0
    started_ns: int = 0
    ended_ns: int = 0


class RobotProcess(EndpointOwner):
    """The simulated robot of a resolved tree (module docstring)."""

    def __init__(self, config: RunConfig, runtime: RuntimeConfig, progress: bool = False):
        robot, _ = run_robots(config)
        self.config, self.rt, self.progress = config, runtime, progress
        self.world = make_world(robot, config.world)
        _, ccfg = config.only_controller()
        dt = self.world.timestep
        self.substeps = max(1, int(round(1.0 / (float(ccfg.control_rate) * dt))))
        self.tick_ns = int(round(dt * 1e9))
        self.period_ns = self.substeps * self.tick_ns
        self.criteria = FallCriteria.for_robot(robot)
        self.motor = MotorModel(robot.effort, runtime.damping_kd, runtime.latency_ticks)
        self.watchdog = Watchdog(int(round(runtime.timeout * 1e9)), runtime.recover,
                                 runtime.watchdog_clock)
        self.encoder = StateEncoder(robot.num_joints, dt)
        self.cmd_reader = CommandReader(robot.num_joints)
        self.recorder = Recorder()
        self.stats = RobotStats()
        self.newest: LowCmd | WireCommand | None = None  # the newest fresh command
        self.cmd_seq = 0
        self.stop_cmd = False
        self._stamps = np.full(_RING, -1, dtype=np.int64)
        self._stamp_seq = np.full(_RING, -1, dtype=np.int64)
        self._zeros = np.zeros(robot.num_joints)
        self.fall: tuple[str, float] | None = None
        self.process_info: dict[str, object] = {}
        self.endpoint: Endpoint | None = None
        self.pacer = Pacer(self.tick_ns, int(runtime.spin * 1e9))
        self.run_state = RUNNING
        self.keeper = CpuKeeper(*keeper_setting(runtime, runtime.robot_cpu, "robot_cpu"))

    # -- life -------------------------------------------------------------------------
    def run(self) -> int:
        """Standby, run and end (module docstring); returns the ``run_state`` it ended with.

        Raises:
            RuntimeFailure: another robot on the topic, no controller, a lost controller."""
        rt = self.rt
        stop = StopSignal()
        try:
            self.endpoint = open_endpoint(rt.domain, (rt.command_topic, LowCmd),
                                          (rt.state_topic, LowState), "robot", "robot",
                                          rt.discovery)
            # before SCHED_FIFO: the keeper's start-up must not inherit it
            self.keeper = start_keeper(rt, rt.robot_cpu, "robot_cpu")
            self.process_info = setup_process(rt.priority, rt.robot_cpu)
            state = self.world.state()
            self.encoder.observe(state)
            with HotPath() as hot:  # before standby: its collection takes ~0.1 s
                if not self._standby(state, stop):
                    return self._end(state, ENDED_SIGNAL if stop.received else ENDED_STOP)
                self.stats.started_ns = now_ns()
                self.watchdog.fresh(self.stats.started_ns, 0)  # the clocks start now
                print(f"anchorwbc robot: armed by command {self.cmd_seq} (pid "
                      f"{os.getpid()})", file=sys.stderr, flush=True)
                loop = self._lockstep if rt.lockstep else self._realtime
                state, ended = loop(state, stop)
                self.stats.ended_ns = now_ns()
            self.process_info.update(python_threads=hot.threads, gc_collected_after=hot.collected)
            return self._end(state, ended)
        finally:
            self.keeper.stop()
            stop.restore()

    def _standby(self, state: RobotState, stop: StopSignal) -> bool:
        """Publish the initial state until a command answers it; False if stopped first."""
        deadline = now_ns() + int(self.rt.connect_timeout * 1e9)
        next_pub = now_ns()
        while True:
            now = now_ns()
            if stop.received or self.stop_cmd:
                return False
            if self.newest is not None:
                return True
            if now > deadline:
                raise RuntimeFailure(f"no controller answered on {self.rt.command_topic} in DDS "
                                     f"domain {self.rt.domain} within "
                                     f"{self.rt.connect_timeout:g} s (runtime.connect_timeout)")
            if now >= next_pub:
                self._publish(0, state, MODE_STANDBY)
                next_pub = now + self.period_ns
            if self.endpoint.wait(next_pub - now):
                self._receive(now_ns())

    def _realtime(self, state: RobotState, stop: StopSignal) -> tuple[RobotState, int]:
        """Tick against the wall clock from now (the arming command answered state 0)."""
        sub, world, motor, watchdog, stats = (self.substeps, self.world, self.motor,
                                              self.watchdog, self.stats)
        pacer, phase = self.pacer, stats.phases.add
        pacer.start(now_ns())
        next_progress = now_ns() + PROGRESS_EVERY_NS
        k = 0
        while True:
            late = pacer.wait(self._idle, self._poll)
            stats.tick_lateness.add(late)
            t_tick = now_ns()
            self._receive(t_tick)
            t1 = now_ns()
            period_start = k % sub == 0
            j = k // sub
            damping = watchdog.check(t_tick, k * self.tick_ns, state.t, late)  # robot clock
            if period_start and j > 0:
                self._publish(j, state, MODE_DAMPING if damping else MODE_ACTIVE)
            t2 = now_ns()
            cmd = motor.push(self.newest)
            tau = motor.torque(state.q[7:], state.v[6:], damping)
            t3 = now_ns()
            if period_start:
                self._record(j, state, cmd, tau, damping)
            t4 = now_ns()
            world.step(tau, 1)
            state = world.state()
            self.encoder.observe(state)
            t5 = now_ns()
            k += 1
            stats.ticks = k
            ended = self._ended(stop, state, k % sub == 0, damping)
            if ended != RUNNING:
                return state, ended
            work = now_ns() - t_tick
            phase(2, t3 - t2)
            phase(4, t5 - t4)
            if period_start:
                phase(1, t2 - t1)
                phase(3, t4 - t3)
            phase(5, t_tick + work - t5)
            stats.tick_work.add(work)
            if work > self.tick_ns:
                stats.overruns += 1
            if self.progress and t_tick > next_progress:
                next_progress = t_tick + PROGRESS_EVERY_NS
                print(f"anchorwbc robot: t = {state.t:.1f} s simulated, "
                      f"{len(watchdog.trips)} watchdog trips", file=sys.stderr)
            pacer.advance()

    def _lockstep(self, state: RobotState, stop: StopSignal) -> tuple[RobotState, int]:
        """Period by period, each command awaited (no wall clock, no watchdog)."""
        world, motor, j = self.world, self.motor, 0
        cmd = self.newest
        phase = self.stats.phases.add
        while True:
            for i in range(self.substeps):
                t0 = now_ns()
                used = motor.push(cmd)
                tau = motor.torque(state.q[7:], state.v[6:], False)
                t1 = now_ns()
                if i == 0:
                    self._record(j, state, used, tau, False)
                    phase(3, now_ns() - t1)
                t2 = now_ns()
                world.step(tau, 1)
                state = world.state()
                self.encoder.observe(state)
                phase(2, t1 - t0)
                phase(4, now_ns() - t2)
                self.stats.ticks += 1
            t0 = now_ns()
            ended = self._ended(stop, state, True, False)
            if ended != RUNNING:
                return state, ended
            j += 1
            t1 = now_ns()
            self._publish(j, state, MODE_ACTIVE)
            phase(5, t1 - t0)
            phase(1, now_ns() - t1)
            cmd = self._await(j, stop)
            if cmd is None:
                return state, (ENDED_SIGNAL if stop.received else
                               ENDED_STOP if self.stop_cmd else ENDED_LOST)

    def _await(self, j: int, stop: StopSignal) -> LowCmd | WireCommand | None:
        """The command answering state ``j`` (lock-step); None if stopped or lost."""
        deadline = now_ns() + int(self.rt.lockstep_timeout * 1e9)
        while not (stop.received or self.stop_cmd):
            newest = self.newest
            if newest is not None and newest.state_seq == j:
                return newest
            if now_ns() > deadline:
                return None
            if self.endpoint.wait(100_000_000):
                self._receive(now_ns())
        return None

    def _ended(self, stop: StopSignal, state: RobotState, period_end: bool,
               damping: bool) -> int:
        """Why the run ends after this tick, or RUNNING."""
        if period_end:
            reason = fall_reason(self.world, self.criteria)
            if reason is not None:
                self.fall = (reason, self.world.time)
                return ENDED_FELL
        if stop.received:
            return ENDED_SIGNAL
        if self.stop_cmd:
            return ENDED_STOP
        trips = self.watchdog.trips
        if damping and trips and state.t - trips[-1].robot_time >= self.rt.end_after_damping:
            return ENDED_DAMPING
        return RUNNING

    # -- messages ---------------------------------------------------------------------
    def _idle(self, ns: int) -> None:
        """Between ticks: wait on DDS for up to ``ns``, taking a command as it arrives."""
        if self.endpoint.wait(ns):
            self._receive(now_ns())

    def _poll(self) -> None:
        """During the spin before a tick: take a command that has arrived (timed now, not
        at the tick: its age is its arrival's)."""
        self._receive(now_ns())

    def _receive(self, now: int) -> None:
        """Take the newest command (if any) received by ``now``."""
        t0 = now_ns()
        data = self.endpoint.take_bytes()
        if data is None:
            return
        msg = self.cmd_reader.read(data) or LowCmd.deserialize(data)
        self.stats.phases.add(0, now_ns() - t0)
        if msg.seq <= self.cmd_seq:
            self.stats.stale += 1
            return
        if self.cmd_seq:
            self.stats.gaps += msg.seq - self.cmd_seq - 1
        self.cmd_seq = msg.seq
        self.stats.received += 1
        self.watchdog.fresh(now, self.stats.ticks * self.tick_ns)  # wall, robot clock
        s = msg.state_seq
        if s > 0 and self._stamp_seq[s % _RING] == s:
            self.stats.command_age.add(now - int(self._stamps[s % _RING]))
        if msg.mode == CMD_STOP:
            self.stop_cmd = True
            return
        self.newest = msg

    def _publish(self, seq: int, state: RobotState, mode: int, run_state: int = RUNNING) -> None:
        stamp = now_ns()
        self._stamps[seq % _RING], self._stamp_seq[seq % _RING] = stamp, seq
        self.endpoint.write_bytes(self.encoder.encode(seq, stamp, state, self.motor.tau, mode,
                                                      run_state, self.cmd_seq))

    def _record(self, j: int, state: RobotState, cmd: LowCmd | WireCommand | None, tau: np.ndarray,
                damping: bool) -> None:
        active = cmd is not None and not damping
        self.recorder.append(**world_columns(self.world, state), seq=j,
                             tau=self.motor.tau_ff if active else self._zeros, tau_applied=tau,
                             cmd_seq=cmd.seq if cmd is not None else 0,
                             cmd_state_seq=cmd.state_seq if cmd is not None else -1,
                             damping=int(damping))

    def _end(self, state: RobotState, run_state: int) -> int:
        """Publish the last state (saying why the stream ends) and wait for its delivery."""
        mode = MODE_DAMPING if self.watchdog.damping else MODE_ACTIVE
        self._publish(len(self.recorder), state, mode, run_state)
        try:
            self.endpoint.writer.wait_for_acks(200_000_000)
        except AttributeError:  # cyclonedds 11.0.1's wait_for_acks fails so on a timeout
            pass  # (no reader acknowledged: the controller is gone)
        self.run_state = run_state
        return run_state

    # -- results ----------------------------------------------------------------------
    def summary(self) -> dict:
        """The robot's figures (``robot.json``)."""
        s, rt = self.stats, self.rt
        wall = max(s.ended_ns - s.started_ns, 0) * 1e-9
        trips = self.watchdog.trips
        return strict_json({
            "run_state": ENDED.get(self.run_state, "running"),
            "lockstep": rt.lockstep, "fell": self.fall is not None,
            "fall_reason": self.fall[0] if self.fall else None,
            "fall_time_s": self.fall[1] if self.fall else None,
            "ticks": s.ticks, "periods": len(self.recorder), "substeps": self.substeps,
            "robot_time_s": self.world.time, "wall_s": wall,
            "commands_received": s.received, "command_gaps": s.gaps,
            "commands_stale": s.stale, "command_rate_hz": rate_hz(s.received, wall),
            "command_age": s.command_age.figures(), "tick_lateness": s.tick_lateness.figures(),
            "tick_work": s.tick_work.figures(), "phases": s.phases.figures(),
            "overruns": s.overruns,
            "slips": self.pacer.slips, "trips": [asdict(t) for t in trips],
            "ticks_late_over_1ms": s.tick_lateness.count_above(1000),
            "recoveries": self.watchdog.recoveries,
            "watchdog_clock": rt.watchdog_clock,
            "watchdog_excused": self.watchdog.excused,
            "damping_after_last_command_ms": 1e3 * trips[0].silence_s if trips else None,
            "timeout_ms": 1e3 * rt.timeout,
            "process": {**self.process_info, "keep_awake": self.keeper.figures()},
        })


def write_robot_outputs(robot: RobotProcess, out: str | Path) -> dict[str, Path]:
    """``log.npz`` (the true state, one row per control period) and ``robot.json``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    robot.recorder.meta.update(scenario="robot", config=json.dumps(robot.config.to_dict(),
                                                                   allow_nan=False))
    paths = {"summary": out / "robot.json"}
    if len(robot.recorder):
        paths["log"] = robot.recorder.save(out / "log.npz", compress=False)  # fast (an exit)
    paths["summary"].write_text(json.dumps(robot.summary(), indent=2, allow_nan=False) + "\n")
    return paths
