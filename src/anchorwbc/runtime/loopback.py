"""``anchorwbc loopback``: the robot and the controller as two processes on one host,
started, watched and stopped by a third that reports the run.

The launcher writes the resolved tree and the ``runtime`` section to ``OUT/run.yaml``,
starts ``anchorwbc robot`` and ``anchorwbc serve`` on it (their outputs in ``OUT/robot``
and ``OUT/serve``; each dies with the launcher, ``PR_SET_PDEATHSIG``), samples both
processes' resident memory every ``rss_every`` seconds, and waits.  When one side fails
the other is given the time its own safety logic needs (the robot: the watchdog and
``runtime.end_after_damping``; the controller: ``runtime.state_timeout``) and then
terminated; every process it started is gone when it returns, whatever happened.  A signal
(Ctrl-C) is passed on to both, which end their run and write what ran.

Then it merges the two logs into the scenario's outputs (:mod:`.results`: ``log.npz``,
``summary.json`` and the figure, as ``anchorwbc walk``/``stand`` write them) and writes
``runtime.json``: the real-time figures of both processes (:mod:`~anchorwbc.runtime.metrics`), the
load average at the start and the end, the RSS samples and their slope.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import psutil
import yaml

from anchorwbc import kernels
from anchorwbc.config.tree import RunConfig, strict_json
from anchorwbc.runtime.metrics import rss_slope
from anchorwbc.runtime.options import RuntimeConfig, RuntimeFailure
from anchorwbc.runtime.results import loopback_run, read_json
from anchorwbc.runtime.signals import StopSignal

POLL_S = 0.05
GRACE_S = 3.0  # s beyond a side's own safety timeouts before it is terminated
TERMINATE_WAIT_S = 5.0


@dataclass
class Child:
    """A started process, its role and its output directory."""

    role: str
    proc: subprocess.Popen
    out: Path
    rss_mb: list[float] = field(default_factory=list)

    @property
    def code(self) -> int | None:
        return self.proc.poll()


def _die_with_parent() -> None:  # runs in the child between fork and exec
    name = ctypes.util.find_library("c")
    if name is not None:
        ctypes.CDLL(name).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG


def describe_exit(code: int | None) -> str:
    if code is None:
        return "still running"
    if code < 0:
        return f"killed by {signal.Signals(-code).name}"
    return f"exit code {code}"


def run_loopback(config: RunConfig, runtime: RuntimeConfig, scenario: str, out: Path,
                 progress: bool = True, rss_every: float = 60.0) -> tuple[dict, object | None]:
    """Run both processes (module docstring); returns (the figures of ``runtime.json``, the
    scenario's run object or None when a side failed).

    Raises:
        RuntimeFailure: a side failed (one line naming it; its outputs are written)."""
    out.mkdir(parents=True, exist_ok=True)
    spec = out / "run.yaml"
    spec.write_text(yaml.safe_dump({**config.to_dict(), "runtime": runtime.to_dict()},
                                   sort_keys=False))
    name, ccfg = config.only_controller()
    # the numba kernels' cache made current before the two processes start: after a change
    # of the kernels' sources the first process to use them compiles them (14 s on a quiet
    # machine, 95 s at load 10), which the robot's connect_timeout would otherwise wait for
    kernels_s = kernels.warmup()
    load_start, steal_start = os.getloadavg(), cpu_steal_s()
    started = time.monotonic()
    children: list[Child] = []
    stop = StopSignal()
    try:
        for role in ("robot", "serve"):
            child_out = out / role
            child_out.mkdir(parents=True, exist_ok=True)
            argv = [sys.executable, "-m", "anchorwbc.cli", role, "--scenario", scenario,
                    "--controller", name, "--config", str(spec), "--out", str(child_out),
                    "--overwrite", *([] if progress else ["--no-progress"])]
            with open(child_out / "stdout.txt", "w", encoding="utf-8") as stdout:
                proc = subprocess.Popen(argv, stdout=stdout, preexec_fn=_die_with_parent)
            children.append(Child(role, proc, child_out))
        rss_t = _watch(children, runtime, stop, rss_every, started)
    finally:
        stop.restore()
        _reap(children)
    robot, serve = children
    report = _report(config, runtime, scenario, name, float(ccfg.control_rate), load_start,
                     robot, serve, rss_t, rss_every, time.monotonic() - started)
    report["kernels_s"] = kernels_s
    report["vm_steal_ms"] = [1e3 * (b - a) for a, b in zip(steal_start, cpu_steal_s(),
                                                            strict=True)]
    failed = [c for c in children if c.code != 0]
    if failed and not (stop.received and all(c.code in (0, 130, 143) for c in children)):
        report["error"] = _failure_line(children, report)
        (out / "runtime.json").write_text(json.dumps(strict_json(report), indent=2) + "\n")
        raise RuntimeFailure(report["error"])
    run = loopback_run(config, scenario, robot.out, serve.out)
    report["summary"] = run.summary
    return report, run


def _watch(children: list[Child], runtime: RuntimeConfig, stop: StopSignal,
           rss_every: float, started: float) -> list[float]:
    """Wait for both to end (module docstring); returns the RSS sample times [s]."""
    robot, serve = children
    rss_t: list[float] = []
    next_rss = started + rss_every
    deadline: float | None = None  # the survivor's time to end on its own
    forwarded = False
    while any(c.code is None for c in children):
        now = time.monotonic()
        if stop.received and not forwarded:
            forwarded = True
            for c in children:
                if c.code is None:
                    c.proc.send_signal(signal.SIGINT)
            deadline = now + runtime.connect_timeout + GRACE_S
        if deadline is None and serve.code is not None and robot.code is None:
            if runtime.lockstep:  # no watchdog to wait for: the robot writes what ran
                robot.proc.send_signal(signal.SIGINT)
            budget = 0.0 if runtime.lockstep else runtime.timeout + runtime.end_after_damping * 4
            deadline = now + budget + GRACE_S
        if deadline is None and robot.code is not None and serve.code is None:
            deadline = now + runtime.state_timeout + GRACE_S
        if deadline is not None and now > deadline:
            break
        if now >= next_rss:
            next_rss += rss_every
            rss_t.append(now - started)
            for c in children:
                c.rss_mb.append(_rss_mb(c.proc.pid))
        time.sleep(POLL_S)
    return rss_t


def _rss_mb(pid: int) -> float:
    try:
        return psutil.Process(pid).memory_info().rss / 2**20
    except psutil.Error:
        return float("nan")


def _reap(children: list[Child]) -> None:
    """Terminate, then kill, whatever still runs, and wait for every child."""
    for c in children:
        if c.code is None:
            c.proc.terminate()
    end = time.monotonic() + TERMINATE_WAIT_S
    for c in children:
        try:
            c.proc.wait(timeout=max(0.0, end - time.monotonic()))
        except subprocess.TimeoutExpired:
            c.proc.kill()
            c.proc.wait()


def _failure_line(children: list[Child], report: dict) -> str:
    robot, serve = children
    figures = report["robot"] or {}
    return (f"the controller {describe_exit(serve.code)}, the robot {describe_exit(robot.code)}"
            f" ({figures.get('run_state', 'no figures')}, {len(figures.get('trips', []))} "
            f"watchdog trips); see {robot.out.parent / 'runtime.json'}")


def _report(config: RunConfig, runtime: RuntimeConfig, scenario: str, name: str, rate: float,
            load_start: tuple[float, ...], robot: Child, serve: Child, rss_t: list[float],
            rss_every: float, wall: float) -> dict:
    rob = _maybe_json(robot.out / "robot.json")
    ctl = _maybe_json(serve.out / "serve.json")
    return {
        "scenario": scenario, "controller_name": name, "lockstep": runtime.lockstep,
        "control_rate_hz": rate, "world_rate_hz": float(config.world.rate),
        "cores": os.cpu_count(), "wall_s": wall,
        "load_average": {"start": list(load_start), "end": list(os.getloadavg())},
        "scheduler": (rob or {}).get("process", {}).get("scheduler", "unknown"),
        "exit": {"robot": robot.code, "controller": serve.code},
        "robot": rob, "controller": ctl, "runtime": runtime.to_dict(),
        "rss": {"every_s": rss_every, "samples": rss_t,
                "robot": {"mb": robot.rss_mb, "slope_mb_per_min": rss_slope(
                    list(zip(rss_t, robot.rss_mb, strict=True)))},
                "controller": {"mb": serve.rss_mb, "slope_mb_per_min": rss_slope(
                    list(zip(rss_t, serve.rss_mb, strict=True)))}},
        "summary": None,
    }


def cpu_steal_s() -> list[float]:
    """Per CPU, the time [s] the hypervisor has run something else while this VM's vCPU
    wanted to run (``steal`` of /proc/stat; zeros where the OS does not report it)."""
    return [getattr(t, "steal", 0.0) for t in psutil.cpu_times(percpu=True)]


def _maybe_json(path: Path) -> dict | None:
    return read_json(path) if path.exists() else None
