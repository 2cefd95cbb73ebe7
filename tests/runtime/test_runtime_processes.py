"""The robot and the controller as processes over DDS: lock-step equivalence with the
in-process loop, and the fault cases of issue #23 (a killed controller or robot, dropped
commands, one slow step, a second controller).  Each test uses a DDS domain of its own and
kills every process it started, whatever happens.  Timings are reported, never asserted."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import time

import numpy as np
import psutil
import pytest

pytest.importorskip("cyclonedds", reason="the runtime commands need the [runtime] extra "
                                         "(cyclonedds)")

from runtime_helpers import (  # noqa: E402
    Processes,
    alive,
    command,
    private_domain,
    read_json,
    realtime_flags,
    wait_for_line,
)

pytestmark = pytest.mark.slow


@pytest.fixture
def procs():
    started = Processes()
    yield started
    started.cleanup()


def _close(a, b, path=""):
    """Summaries equal to 1e-9 relative (wall-clock solve times aside), as
    scripts/compare_summaries.py checks them."""
    if isinstance(a, dict):
        assert set(a) == set(b), path
        for k in a:
            if not k.startswith("solve_time"):
                _close(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _close(x, y, f"{path}[{i}]")
    elif isinstance(a, bool) or not isinstance(a, int | float):
        assert a == b, path
    else:
        assert abs(a - b) <= 1e-9 * max(1.0, abs(a), abs(b)), (path, a, b)


@pytest.mark.parametrize("scenario, controller, seconds", [("walk", "standard", 2.5),
                                                           ("stand", "proposed", 1.0)])
def test_lockstep_loopback_equals_the_in_process_run(scenario, controller, seconds, tmp_path,
                                                     procs):
    from anchorwbc.config import Layer, resolve_command, strict_json
    from anchorwbc.scenarios.stand import run_stand
    from anchorwbc.scenarios.walk import run_walk

    tree = resolve_command(scenario, [controller],
                           [Layer("test", {"scenario": {"seconds": seconds}})])
    inproc = (run_walk if scenario == "walk" else run_stand)(tree)
    out = tmp_path / "lb"
    proc = procs.start(command("loopback", "--lockstep", "--scenario", scenario, "--controller",
                               controller, "--seconds", str(seconds), "--domain",
                               str(private_domain()), "--out", str(out), "--no-progress"),
                       stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    loop = read_json(out / "summary.json")
    assert loop["config"] == json.loads(json.dumps(tree.to_dict()))
    target = loop.pop("target_world_m", None)  # stand.write_outputs adds it to the file
    if scenario == "stand":
        assert target == inproc.target_world.tolist()
    _close(strict_json(inproc.summary), {k: v for k, v in loop.items() if k != "config"})
    log = np.load(out / "log.npz")
    ref = inproc.result.recorder.arrays()
    for key, column in ref.items():
        if key != "solve_time_us":
            assert np.array_equal(log[key], column, equal_nan=True), key
    assert read_json(out / "runtime.json")["robot"]["commands_received"] == len(ref["t"]) + 1


def _loopback(procs, tmp_path, *extra):
    out = tmp_path / "lb"
    proc = procs.start(command("loopback", "--domain", str(private_domain()), "--out", str(out),
                               *extra), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    return proc, out


def test_killed_controller_puts_the_robot_in_damping_and_leaves_no_process(tmp_path, procs):
    # a 50 ms watchdog: a loaded machine's own hiccups (up to ~20 ms seen) do not trip it
    # before the kill (damping holds once entered)
    flags = [f for f in realtime_flags() if f not in ("--timeout", "0.1")]
    pinned = any(f.startswith("runtime.serve_cpu") for f in flags)
    keep = ["--set", "runtime.keep_awake=true"] if pinned else []  # a keeper per process
    proc, out = _loopback(procs, tmp_path, "--seconds", "8", "--timeout", "0.05", *flags, *keep)
    wait_for_line(proc, "armed")
    time.sleep(1.0)  # mid-walk
    children = {p: " ".join(psutil_cmdline(p)) for p in procs.descendants(proc)}
    serve = [p for p, cmd in children.items() if " serve " in f"{cmd} "]
    assert len(serve) == 1, children
    keepers = _keepers(children)
    assert len(keepers) == (2 if pinned else 0), children
    killed_at = time.monotonic()
    os.kill(serve[0], signal.SIGKILL)
    _, err = proc.communicate(timeout=120)
    print(f"loopback ended {time.monotonic() - killed_at:.2f} s after the kill")
    assert proc.returncode == 1
    errors = [line for line in err.splitlines() if "anchorwbc loopback: error" in line]
    assert len(errors) == 1 and "controller killed by SIGKILL" in errors[0], err
    assert "Traceback" not in err, err
    robot = read_json(out / "robot" / "robot.json")
    assert robot["run_state"] in ("ended in damping mode", "fell")  # damping holds to the end
    log = np.load(out / "robot" / "log.npz")
    last_command = log["t"][int(np.argmax(log["cmd_seq"]))]  # robot time of its arrival
    trip = robot["trips"][-1]
    print(f"damping {1e3 * trip['silence_s']:.2f} ms after the last command (timeout "
          f"{robot['timeout_ms']:g} ms); {len(robot['trips'])} trips")
    assert trip["robot_time"] >= last_command and trip["silence_s"] > robot["timeout_ms"] / 1e3
    damping = log["damping"]
    assert damping[-1] == 1 and np.all(np.diff(damping) >= 0)  # damping holds once entered
    assert np.all(log["tau"][damping == 1] == 0.0)
    assert alive(children) == [] and alive([proc.pid]) == []


def _keepers(children: dict[int, str]) -> list[int]:
    """The CPU keepers among ``children`` (pid -> command line), each checked to be
    SCHED_IDLE with its parent's CPU affinity (:mod:`anchorwbc.runtime.keeper`)."""
    keepers = [p for p, cmd in children.items() if "PR_SET_PDEATHSIG" in cmd]
    for pid in keepers:
        assert os.sched_getscheduler(pid) == os.SCHED_IDLE
        parent = psutil.Process(pid).ppid()
        assert os.sched_getaffinity(pid) == os.sched_getaffinity(parent), children
    return keepers


def psutil_cmdline(pid):
    try:
        return psutil.Process(pid).cmdline()
    except psutil.Error:
        return []


def test_killed_robot_ends_the_controller_with_one_line(tmp_path, procs):
    # standing, with a watchdog lenient enough for a loaded machine: the robot is up
    # and served when it is killed
    common = ["--domain", str(private_domain()), "--scenario", "stand", "--seconds", "60",
              "--timeout", "0.5", "--set", "runtime.recover=true"]
    cpus = sorted(os.sched_getaffinity(0))
    if len(cpus) >= 2:  # pinned (normal scheduler), each with its CPU keeper
        common += ["--set", f"runtime.robot_cpu={cpus[0]}", "--set",
                   f"runtime.serve_cpu={cpus[1]}", "--set", "runtime.keep_awake=true"]
    robot = procs.start(command("robot", *common, "--out", str(tmp_path / "r"),
                                "--no-progress"), stdout=subprocess.DEVNULL,
                        stderr=subprocess.PIPE)
    serve = procs.start(command("serve", *common, "--out", str(tmp_path / "s")),
                        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    wait_for_line(robot, "armed")
    time.sleep(1.0)
    keepers = _keepers({p: " ".join(psutil_cmdline(p)) for p in procs.descendants(robot)})
    assert len(keepers) == (1 if len(cpus) >= 2 else 0)
    killed_at = time.monotonic()
    robot.kill()
    robot.wait(timeout=30)
    first = wait_for_line(serve, "error", timeout=60)[-1]
    said = time.monotonic() - killed_at
    _, err = serve.communicate(timeout=60)
    err = first + err
    print(f"the controller said why {said:.3f} s and exited {time.monotonic() - killed_at:.3f} s "
          f"after the kill")
    assert serve.returncode == 1, err
    errors = [line for line in err.splitlines() if "error" in line]
    assert len(errors) == 1 and "anchorwbc serve: error: no state from the robot" in errors[0]
    assert "Traceback" not in err
    figures = read_json(tmp_path / "s" / "serve.json")
    assert figures["steps"] > 0
    deadline = time.monotonic() + 10
    while alive(keepers) and time.monotonic() < deadline:  # init reaps an orphan's zombie
        time.sleep(0.05)
    assert alive(keepers) == [], "the robot's CPU keeper outlived its SIGKILL"
    assert figures["process"]["keep_awake"]["ran"] == (len(cpus) >= 2)


def test_dropped_commands_are_counted(tmp_path, procs):
    proc, out = _loopback(procs, tmp_path, "--seconds", "4", "--control-rate", "500",
                          "--set", "runtime.fault_drop=0.05", "--set", "runtime.fault_seed=4",
                          "--no-progress", *realtime_flags())
    _, err = proc.communicate(timeout=600)
    report = read_json(out / "runtime.json")
    ctl, robot = report["controller"], report["robot"]
    print(f"{ctl['dropped']} of {ctl['steps']} commands dropped; robot: "
          f"{robot['command_gaps']} sequence gaps, {len(robot['trips'])} trips; result: "
          f"{report['summary'] and report['summary']['steps_completed']} steps, fell "
          f"{report['summary'] and report['summary']['fell']}")
    n, dropped = ctl["steps"], ctl["dropped"]
    assert proc.returncode == 0, err
    assert ctl["sent"] + dropped == n
    sigma = math.sqrt(n * 0.05 * 0.95)
    assert abs(dropped - 0.05 * n) < 5 * sigma  # the drop rate asked for
    assert robot["command_gaps"] >= dropped - 1  # every drop is a gap the robot saw
    assert isinstance(report["summary"]["fell"], bool)


def test_one_slow_step_is_a_miss_and_trips_the_watchdog(tmp_path, procs):
    # standing, the watchdog recovering: a loaded machine's own late steps (counted) do not
    # end the run before the slow one
    flags = [f for f in realtime_flags() if f not in ("--timeout", "0.1")]  # 10 ms here
    proc, out = _loopback(procs, tmp_path, "--scenario", "stand", "--seconds", "3", "--set",
                          "runtime.fault_stall_at=1.5", "--set", "runtime.recover=true",
                          "--no-progress", *flags)
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    report = read_json(out / "runtime.json")
    ctl, robot = report["controller"], report["robot"]
    assert report["exit"] == {"robot": 0, "controller": 0}
    log = np.load(out / "serve" / "log.npz")
    stalled = int(np.searchsorted(log["t"], 1.5))
    assert log["missed"][stalled] == 1 and log["step_us"][stalled] > 20e3
    assert ctl["missed"] >= 1
    trips = robot["trips"]
    print(f"misses {ctl['missed']} of {ctl['steps']}, trips {trips}, robot {robot['run_state']}")
    stall_trips = [t for t in trips if 1.5 <= t["robot_time"] <= 1.6]
    assert stall_trips and stall_trips[0]["silence_s"] > 0.010
    assert robot["recoveries"] >= len(trips) - 1  # fresh commands ended each damping
    assert robot["run_state"] in ("fell", "stopped by the controller")


def test_a_second_controller_refuses_to_start(tmp_path, procs):
    domain = str(private_domain())
    robot = procs.start(command("robot", "--domain", domain, "--out", str(tmp_path / "r"),
                                "--no-progress", "--lockstep"),
                        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    first = procs.start(command("serve", "--domain", domain, "--out", str(tmp_path / "s1"),
                                "--lockstep"),
                        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wait_for_line(robot, "armed")
    second = procs.start(command("serve", "--domain", domain, "--out", str(tmp_path / "s2"),
                                 "--lockstep"),
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, err = second.communicate(timeout=120)
    assert second.returncode == 1
    lines = err.strip().splitlines()
    assert "another controller already publishes anchorwbc_lowcmd" in lines[-1]
    assert f"pid {first.pid}" in lines[-1] and "Traceback" not in err
    assert first.poll() is None  # the first one goes on
