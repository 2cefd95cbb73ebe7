"""``anchorwbc serve``: the controller as a process of its own, on a robot's state stream.

It refuses to start when another controller already publishes commands on the topic, then
waits for the robot's first state, builds the scenario's reference from it
(:mod:`.scenario`), warms its QPs up on that state (real time only: the first solve of a
stance builds its QP, tens of milliseconds) and serves: each time a state arrives (waited
for by :class:`~anchorwbc.runtime.poller.StatePoller`: on DDS, or with
``runtime.state_spin`` and pinned, a short spin around its expected publication) it takes
the newest, rebuilds the state
(:class:`~anchorwbc.runtime.codec.PassthroughEstimator`, then the tree's estimator), runs
the planner's reference and the whole-body controller (any registered one) and publishes
the torque command answering that state.

Per step it records the step time (state taken -> command written), the age of the state
it used (now − the robot's publication stamp) and whether it *missed* its deadline (the
command written more than one control period after the state's publication: the robot has
then published the next state).  A state superseded before the controller got to it is
*skipped* (counted).  After ``n_steps`` periods it sends the stop command; the robot ending
its stream (fall, signal, damping) ends it too.  If the stream stops for
``runtime.state_timeout`` the robot is gone: exit 1 with one line.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from anchorwbc import kernels
from anchorwbc.config.tree import RunConfig, strict_json
from anchorwbc.controllers import make_controller
from anchorwbc.model import NominalModel
from anchorwbc.planning.footsteps import save_plan
from anchorwbc.recorder import Recorder
from anchorwbc.robots.variants import run_robots
from anchorwbc.runtime.clock import HotPath, now_ns, setup_process, sleep_until
from anchorwbc.runtime.codec import PassthroughEstimator
from anchorwbc.runtime.keeper import CpuKeeper, keeper_setting, start_keeper
from anchorwbc.runtime.messages import (
    CMD_ACTIVE,
    CMD_STOP,
    ENDED,
    RUNNING,
    LowCmd,
    LowState,
)
from anchorwbc.runtime.metrics import Histogram, Phases, rate_hz
from anchorwbc.runtime.options import RuntimeConfig, RuntimeFailure
from anchorwbc.runtime.poller import StatePoller, spin_setting
from anchorwbc.runtime.scenario import ControllerSide, build_side
from anchorwbc.runtime.signals import StopSignal
from anchorwbc.runtime.transport import Endpoint, EndpointOwner, open_endpoint
from anchorwbc.runtime.wire import CommandWriter, StateReader, WireState
from anchorwbc.simulation import controller_columns

END_WAIT_NS = 1_000_000_000  # after the stop command: wait this long for the last state

#: The phases of a served step, timed in order (:attr:`ServeStats.phases`) -- the state's
#: transit (robot's publication stamp -> this process woken by it: the robot's encoding and
#: write, DDS, the wake-up), taking it (DDS take and decoding), the estimator, the
#: planner's reference, the whole-body controller, publishing the command (encoding and
#: DDS write), and the bookkeeping after it (figures, log row).
SERVE_PHASES = ("transit", "take", "estimate", "reference", "control", "publish", "record")


@dataclass
class ServeStats:
    """What the controller counts and times while it serves."""

    step_time: Histogram = field(default_factory=Histogram)
    state_age: Histogram = field(default_factory=Histogram)
    steps: int = 0
    sent: int = 0
    dropped: int = 0
    skipped: int = 0
    missed: int = 0
    qp_failures: int = 0
    first_ns: int = 0
    last_ns: int = 0
    warmup_s: float = 0.0
    kernels_s: float = 0.0
    phases: Phases = field(default_factory=lambda: Phases(SERVE_PHASES))


class ControllerProcess(EndpointOwner):
    """The controller of a resolved tree running ``scenario`` (module docstring)."""

    def __init__(self, config: RunConfig, runtime: RuntimeConfig, scenario: str = "walk"):
        name, ccfg = config.only_controller()
        _, robot = run_robots(config)
        self.config, self.rt, self.scenario = config, runtime, scenario
        self.controller = make_controller(name, NominalModel(robot), ccfg)
        self.estimator = PassthroughEstimator(config.estimator, robot.num_joints)
        self.cmd = CommandWriter(robot.num_joints)
        self.cmd_seq = 0  # the last command's number
        self.state_reader = StateReader(robot.num_joints)
        self.recorder = Recorder()
        self.stats = ServeStats()
        self.rng = np.random.default_rng(runtime.fault_seed)
        self.side: ControllerSide | None = None
        self.end = "running"
        self.failure: tuple[str, float] | None = None
        self.robot_end: str | None = None
        self.process_info: dict[str, object] = {}
        self.endpoint: Endpoint | None = None
        self.started = False  # the controller was reset on the robot's first state
        self.spin_ns, self.spin_why = spin_setting(runtime)
        self.poller: StatePoller | None = None
        self.keeper = CpuKeeper(*keeper_setting(runtime, runtime.serve_cpu, "serve_cpu"))

    def run(self) -> str:
        """Check the topic, wait for the robot, set up, serve; returns how it ended.

        Raises:
            RuntimeFailure: another controller on the topic, no robot, or a robot gone."""
        rt = self.rt
        stop = StopSignal()
        try:
            # the numba kernels loaded (or, with a stale cache, compiled: tens of seconds)
            # before the robot is waited for, not in the QPs' warm-up on its first state
            self.stats.kernels_s = kernels.warmup()
            self.endpoint = open_endpoint(rt.domain, (rt.state_topic, LowState),
                                          (rt.command_topic, LowCmd), "serve", "controller",
                                          rt.discovery)
            # before SCHED_FIFO: the keeper's start-up must not inherit it
            self.keeper = start_keeper(rt, rt.serve_cpu, "serve_cpu")
            self.process_info = setup_process(rt.priority, rt.serve_cpu)
            self.poller = StatePoller(self.endpoint, self.spin_ns)
            first = self._first_state(stop)
            if first is None:
                self.end = "stopped by a signal before the robot answered"
                return self.end
            truth, seen = self.estimator(first)
            self.side = build_side(self.scenario, self.config, self.controller, truth)
            if rt.warmup and not rt.lockstep:
                self._warm_up(truth, seen)
            self.controller.reset(seen.q, seen.v, seen.t)
            self.started = True
            with HotPath() as hot:
                self.end = self._serve(stop)
            self.process_info.update(python_threads=hot.threads, gc_collected_after=hot.collected)
            return self.end
        finally:
            self.keeper.stop()
            stop.restore()

    def _first_state(self, stop: StopSignal) -> LowState | None:
        deadline = now_ns() + int(self.rt.connect_timeout * 1e9)
        while not stop.received:
            if now_ns() > deadline:
                raise RuntimeFailure(f"no state from a robot on {self.rt.state_topic} in DDS "
                                     f"domain {self.rt.domain} within "
                                     f"{self.rt.connect_timeout:g} s (runtime.connect_timeout)")
            if self.endpoint.wait(100_000_000):
                msg = self._take()
                if msg is not None and msg.run_state == RUNNING:
                    return msg
        return None

    def _take(self) -> LowState | WireState | None:
        """The newest state, or None."""
        return self._decode(self.endpoint.take_bytes())

    def _decode(self, data: bytes | None) -> LowState | WireState | None:
        """A state's bytes read (:mod:`.wire`; a sample of another shape through the
        binding's deserialisation); None for None."""
        if data is None:
            return None
        return self.state_reader.read(data) or LowState.deserialize(data)

    def _warm_up(self, truth, seen) -> None:
        """Solve each stance's QP twice on the first state (its first solve builds it), then
        rebuild the reference (its gait may have cached the warm-up's times)."""
        t0 = now_ns()
        side = self.side
        for t in side.stance_times:
            for _ in range(2):
                self.controller.step(seen.q, seen.v, t, side.reference(t, truth))
        self.side = build_side(self.scenario, self.config, self.controller, truth)
        self.stats.warmup_s = (now_ns() - t0) * 1e-9

    def _serve(self, stop: StopSignal) -> str:
        """The control loop; returns how it ended."""
        rt, ctl, cmd, side, stats = self.rt, self.controller, self.cmd, self.side, self.stats
        endpoint, estimator, record = self.endpoint, self.estimator, self.recorder.append
        decode, write = self._decode, endpoint.write_bytes
        period_ns = int(round(side.period * 1e9))
        timeout = rt.lockstep_timeout if rt.lockstep else rt.state_timeout
        timeout_ns = int(timeout * 1e9)
        offset = 0 if rt.shared_clock else None  # robot stamp -> this clock [ns]
        stall_at = rt.fault_stall_at
        last, expected = -1, None  # the last state served; the next one's publication [ns]
        phase = stats.phases.add
        poll = self.poller.next
        while True:
            if stop.received:
                return self._stop(last, "stopped by a signal")
            got = poll(expected, timeout_ns)
            if got is None:
                if stop.received:
                    continue
                raise RuntimeFailure(f"no state from the robot for {timeout:g} s (runtime."
                                     f"{'lockstep' if rt.lockstep else 'state'}_timeout): the "
                                     f"robot is gone")
            t_wake, data = got
            msg = decode(data)
            if msg is None:
                continue
            t_recv = now_ns()
            if msg.run_state != RUNNING:
                self.robot_end = ENDED.get(msg.run_state, "ended")
                return f"the robot {self.robot_end}"
            seq = msg.seq
            if seq <= last:
                continue
            if seq >= side.n_steps:
                return self._stop(seq, "done")
            if last >= 0:
                stats.skipped += seq - last - 1
            truth, seen = estimator(msg)
            t_est = now_ns()
            ref = side.reference(truth.t, truth)
            t_ref = now_ns()
            out = ctl.step(seen.q, seen.v, seen.t, ref)
            if stall_at is not None and truth.t >= stall_at:
                stall_at = None
                sleep_until(now_ns() + int(rt.fault_stall * 1e9), int(rt.spin * 1e9))
            t_ctl = now_ns()
            self.cmd_seq += 1
            data = cmd.write(self.cmd_seq, seq, CMD_ACTIVE, out.tau)
            if rt.fault_drop and seq > 0 and self.rng.random() < rt.fault_drop:
                stats.dropped += 1
            else:
                write(data)
                stats.sent += 1
            t_sent = now_ns()
            last = seq
            if not rt.shared_clock:  # the best case so far stands for the clock offset
                lag = t_recv - msg.stamp_ns
                offset = lag if offset is None or lag < offset else offset
            published = msg.stamp_ns + offset
            expected = published + period_ns
            missed = not rt.lockstep and t_sent > published + period_ns
            stats.missed += missed
            stats.step_time.add(t_sent - t_recv)
            stats.state_age.add(t_recv - published)
            stats.steps += 1
            stats.first_ns = stats.first_ns or t_recv
            stats.last_ns = t_sent
            stats.qp_failures += int(out.fallback)
            record(**{**out.log, **controller_columns(ref, out), "t": truth.t,
                      "state_seq": seq, "step_us": (t_sent - t_recv) * 1e-3,
                      "state_age_us": (t_recv - published) * 1e-3, "missed": int(missed)})
            phase(0, t_wake - published)
            phase(1, t_recv - t_wake)
            phase(2, t_est - t_recv)
            phase(3, t_ref - t_est)
            phase(4, t_ctl - t_ref)
            phase(5, t_sent - t_ctl)
            phase(6, now_ns() - t_sent)
            if not out.ok:
                self.failure = (f"controller failure: {out.status}", truth.t)
                return self._stop(seq, self.failure[0])

    def _stop(self, seq: int, why: str) -> str:
        """Send the stop command answering ``seq`` and wait for the robot's last state."""
        self.cmd_seq += 1
        self.endpoint.write_bytes(self.cmd.write(self.cmd_seq, max(seq, 0), CMD_STOP, None))
        deadline = now_ns() + END_WAIT_NS
        while now_ns() < deadline:
            if self.endpoint.wait(deadline - now_ns()):
                msg = self._take()
                if msg is not None and msg.run_state != RUNNING:
                    self.robot_end = ENDED.get(msg.run_state, "ended")
                    break
        return why

    def summary(self) -> dict:
        """The controller's figures and its own run summary (``serve.json``)."""
        s, side = self.stats, self.side
        log = self.recorder.arrays()
        own = self.controller.summary(log) if self.started and len(self.recorder) else {}
        wall = max(s.last_ns - s.first_ns, 0) * 1e-9
        return strict_json({
            "end": self.end, "robot_end": self.robot_end, "scenario": self.scenario,
            "controller": self.controller.name, "lockstep": self.rt.lockstep,
            "steps": s.steps, "n_steps": side.n_steps if side else None,
            "seconds": side.seconds if side else None, "sent": s.sent, "dropped": s.dropped,
            "states_skipped": s.skipped, "missed": None if self.rt.lockstep else s.missed,
            "missed_fraction": (None if self.rt.lockstep or not s.steps else s.missed / s.steps),
            "rate_hz": rate_hz(s.steps - 1, wall), "step_time": s.step_time.figures(),
            "state_age": s.state_age.figures(), "phases": s.phases.figures(),
            "qp_failures": s.qp_failures,
            "failure": list(self.failure) if self.failure else None, "warmup_s": s.warmup_s,
            "kernels_s": s.kernels_s,
            "controller_summary": own,
            "run_meta": self.controller.run_meta() if self.started else {},
            "start_com": side.start_com if side else None,
            "target": side.target if side is not None and side.target is not None else None,
            "process": {**self.process_info, "keep_awake": self.keeper.figures()},
            "spin": self.poller.counts.figures(self.spin_ns, self.spin_why) if self.poller
            else None,
        })


def write_serve_outputs(serve: ControllerProcess, out: str | Path) -> dict[str, Path]:
    """``log.npz`` (the controller's columns, one row per step), ``serve.json`` and, for a
    walk, ``plan.json`` (the footstep plan it walked)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    serve.recorder.meta.update(scenario=serve.scenario, controller=serve.controller.name,
                               config=json.dumps(serve.config.to_dict(), allow_nan=False))
    paths = {"summary": out / "serve.json"}
    if len(serve.recorder):
        paths["log"] = serve.recorder.save(out / "log.npz", compress=False)  # fast (an exit)
    if serve.side is not None and serve.side.plan is not None:
        paths["plan"] = out / "plan.json"
        save_plan(serve.side.plan, paths["plan"])
    paths["summary"].write_text(json.dumps(serve.summary(), indent=2, allow_nan=False) + "\n")
    return paths
