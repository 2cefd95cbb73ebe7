"""The CPU keeper of ``runtime.keep_awake`` (:mod:`anchorwbc.runtime.keeper`): when it runs,
that it is SCHED_IDLE on its parent's CPU, and that it never outlives its parent (stopped,
or its parent killed with SIGKILL).  No DDS and no timing assertions."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import psutil
import pytest

from anchorwbc.runtime.keeper import CpuKeeper, keeper_setting, start_keeper
from anchorwbc.runtime.options import RuntimeConfig

GONE_S = 10.0  # how long a dead parent's keeper may take to be reaped by init (generous)


def _cpu() -> int:
    """A CPU of this process, or skip where SCHED_IDLE or affinity is not there."""
    if not hasattr(os, "SCHED_IDLE") or not hasattr(os, "sched_setaffinity"):
        pytest.skip("SCHED_IDLE and CPU affinity are Linux-only")
    return max(os.sched_getaffinity(0))


def _gone(pid: int, within: float = GONE_S) -> bool:
    """``pid`` ended (a zombie counts as ended) within ``within`` seconds."""
    deadline = time.monotonic() + within
    while True:
        try:
            if psutil.Process(pid).status() == psutil.STATUS_ZOMBIE:
                return True
        except psutil.NoSuchProcess:
            return True
        if time.monotonic() >= deadline:
            return False
        time.sleep(0.05)


@pytest.mark.parametrize("options, cpu, runs, why", [
    ({}, 0, False, "off (runtime.keep_awake = false)"),
    ({"keep_awake": True, "lockstep": True}, 0, False, "off (lock-step"),
    ({"keep_awake": True}, None, False, "not pinned (runtime.serve_cpu unset)"),
    ({"keep_awake": True}, 10_000, False, "CPU 10000 is not one of this process's CPUs"),
])
def test_keeper_setting_says_why_it_does_not_run(options, cpu, runs, why):
    got, said = keeper_setting(RuntimeConfig(**options), cpu, "serve_cpu")
    assert (got is not None) == runs and why in said


def test_keeper_is_off_by_default_and_a_stopped_keeper_that_never_ran_is_fine():
    keeper = start_keeper(RuntimeConfig(), 0, "robot_cpu")
    keeper.stop()
    assert keeper.proc is None and keeper.figures()["ran"] is False


def test_keeper_is_sched_idle_on_the_cpu_and_ends_when_stopped():
    cpu = _cpu()
    keeper = start_keeper(RuntimeConfig(keep_awake=True), cpu, "robot_cpu")
    try:
        pid = keeper.proc.pid
        assert os.sched_getscheduler(pid) == os.SCHED_IDLE
        assert os.sched_getaffinity(pid) == {cpu}
        assert psutil.Process(pid).ppid() == os.getpid()
        figures = keeper.figures()
        assert figures["ran"] and figures["scheduler"] == "SCHED_IDLE" and figures["cpus"] == [cpu]
    finally:
        keeper.stop()
    assert _gone(pid, 0.0)
    keeper.stop()  # idempotent
    assert keeper.figures()["alive_at_stop"] is True and keeper.dma_fd is None


def test_a_keeper_that_cannot_start_says_why_and_leaves_nothing(capsys):
    _cpu()
    # children the test session already has (e.g. multiprocessing's resource tracker,
    # started by earlier tests) are not the keeper's
    before = {c.pid for c in psutil.Process().children()}
    keeper = CpuKeeper(10_000, "on, CPU 10000")  # no such CPU: the child's pinning fails
    keeper.start()
    assert keeper.proc is None
    figures = keeper.figures()
    assert not figures["ran"] and figures["setting"].startswith("failed: CPU 10000")
    assert "runtime.keep_awake: failed" in capsys.readouterr().err
    assert {c.pid for c in psutil.Process().children()} <= before


PARENT = """
import os, sys, time
from anchorwbc.runtime.keeper import CpuKeeper
keeper = CpuKeeper(int(sys.argv[1]), "test")
keeper.start()
os.sched_setaffinity(0, {int(sys.argv[1])})
print(keeper.proc.pid, flush=True)
time.sleep(600)
"""


def test_no_keeper_survives_a_sigkill_of_its_parent():
    cpu = _cpu()
    parent = subprocess.Popen([sys.executable, "-c", PARENT, str(cpu)], stdout=subprocess.PIPE,
                              text=True, start_new_session=True)
    keeper = None
    try:
        keeper = int(parent.stdout.readline())
        assert os.sched_getscheduler(keeper) == os.SCHED_IDLE
        assert os.sched_getaffinity(keeper) == os.sched_getaffinity(parent.pid) == {cpu}
        parent.send_signal(signal.SIGKILL)
        parent.wait(timeout=30)
        assert _gone(keeper), "the keeper outlived its parent's SIGKILL"
    finally:
        for pid in (parent.pid, keeper):
            if pid is not None:
                try:
                    os.kill(pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
        parent.stdout.close()
