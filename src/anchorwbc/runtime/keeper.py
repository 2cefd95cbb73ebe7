"""Keeping a real-time process's CPU awake while it sleeps: ``runtime.keep_awake``.

Between two ticks the robot waits on DDS and the controller waits for the next state; on a
virtual machine whose idle vCPU halts (no cpuidle driver: idle = HLT) the host then runs
other work on the physical core, and the process wakes on cold caches.  Measured on the
2-core development VM (docs/runtime.md): the standard controller's QP step takes a median
230-262 µs back to back but 415-549 µs after a 1.5 ms sleep; in a 500 Hz loopback its
``control`` phase had a median of 555 µs against 320 µs with the CPU kept busy.

:class:`CpuKeeper` starts one child process pinned to the real-time process's CPU and
scheduled SCHED_IDLE, which busy-loops, so the CPU never enters its idle loop.  SCHED_IDLE
has a CFS weight of 3 against a normal process's 1024 and is below every SCHED_FIFO
process, so it takes almost nothing from the process it keeps awake or from any other; and
it is not real-time, so it cannot run into the kernel's real-time throttling
(``/proc/sys/kernel/sched_rt_runtime_us``), which a SCHED_FIFO busy-wait of most of the
period does (``runtime.state_spin``: :mod:`.poller`).  Its cost: the CPU it is pinned to
is 100 % busy for the whole run (power and heat on a robot; on a shared VM a core taken
from the host's other guests); an ordinary process that runs on that CPU gets 1024/1027
of it.

The keeper never outlives its parent: the child asks for SIGKILL when its parent dies
(``PR_SET_PDEATHSIG``, then checks that its parent is still the one that started it, which
closes the race of a parent dying before the request), and the parent kills it on every
exit path (:meth:`CpuKeeper.stop`, called by the runtime processes' ``close``).  The death
signal is tied to the thread that started the child: the runtime processes start it from
their main thread, which lives as long as they do.

Where ``/dev/cpu_dma_latency`` is there and writable the keeper also holds it open with a
0 written (the PM QoS request that keeps a bare-metal CPU out of deep C-states while it is
held); on a VM without a cpuidle driver it changes nothing.  The child script is given to
``python -I -S -c`` (no ``preexec_fn``: the DDS threads may already run), so it imports only
the standard library.
"""

from __future__ import annotations

import os
import select
import struct
import subprocess
import sys
from dataclasses import dataclass, field

from anchorwbc.runtime.options import RuntimeConfig

READY_S = 10.0  # the child's start-up (an interpreter without site: ~20 ms, 1 s at load 10)
DMA_LATENCY = "/dev/cpu_dma_latency"

#: The keeper's code, run as ``python -I -S -c CHILD PARENT_PID CPU``; it dies with its
#: parent, pins itself, goes SCHED_IDLE, says "ready" and spins.
CHILD = """
import ctypes, os, signal, sys
parent, cpu = int(sys.argv[1]), int(sys.argv[2])
libc = ctypes.CDLL(None, use_errno=True)
if libc.prctl(1, int(signal.SIGKILL), 0, 0, 0) != 0:  # PR_SET_PDEATHSIG
    sys.exit("prctl(PR_SET_PDEATHSIG): " + os.strerror(ctypes.get_errno()))
if os.getppid() != parent:  # the parent died before the request: nothing to keep awake
    os._exit(0)
try:
    os.sched_setaffinity(0, {cpu})
    os.sched_setscheduler(0, os.SCHED_IDLE, os.sched_param(0))
except (OSError, AttributeError) as exc:
    sys.exit(f"CPU {cpu}, SCHED_IDLE: {exc}")
sys.stdout.write("ready\\n")
sys.stdout.flush()
while True:
    pass
"""


def keeper_setting(rt: RuntimeConfig, cpu: int | None, option: str) -> tuple[int | None, str]:
    """The CPU a process's keeper holds (None: no keeper) and why, from the runtime options;
    ``cpu`` is the process's ``runtime.<option>``."""
    if not rt.keep_awake:
        return None, "off (runtime.keep_awake = false)"
    if rt.lockstep:
        return None, "off (lock-step: no wall clock to keep)"
    if cpu is None:
        return None, f"off: the process is not pinned (runtime.{option} unset)"
    if cpu not in os.sched_getaffinity(0):  # the process's pinning then fails, saying so
        return None, f"off: CPU {cpu} is not one of this process's CPUs"
    return cpu, f"on, CPU {cpu}"


@dataclass
class CpuKeeper:
    """The keeper of one process (module docstring): :meth:`~CpuKeeper.start`, then
    :meth:`~CpuKeeper.stop`."""

    cpu: int | None
    why: str
    proc: subprocess.Popen | None = None
    dma_fd: int | None = None
    figures_: dict[str, object] = field(default_factory=dict)

    def start(self) -> None:
        """Start the child on :attr:`cpu` (nothing for None) and hold the PM QoS request;
        a keeper that cannot start is reported in :meth:`figures` and on stderr (the run
        goes on: only its timing is affected)."""
        if self.cpu is None:
            return
        self.proc = subprocess.Popen(
            [sys.executable, "-I", "-S", "-c", CHILD, str(os.getpid()), str(self.cpu)],
            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        ready, _, _ = select.select([self.proc.stdout], [], [], READY_S)
        line = self.proc.stdout.readline().decode(errors="replace").strip() if ready else ""
        if line != "ready":
            self.proc.kill()
            self.proc.wait()
            err = self.proc.stderr.read().decode(errors="replace").strip().splitlines()
            self.stop()
            self.why = (f"failed: {err[-1] if err else f'no answer within {READY_S:g} s'}"
                        f" (CPU {self.cpu} not kept awake)")
            self.proc = None
            print(f"anchorwbc: runtime.keep_awake: {self.why}", file=sys.stderr, flush=True)
            return
        self.figures_ = {"pid": self.proc.pid, "scheduler": _scheduler(self.proc.pid),
                         "cpus": sorted(os.sched_getaffinity(self.proc.pid))}
        self.dma_fd, self.figures_["cpu_dma_latency"] = hold_dma_latency()

    def stop(self) -> None:
        """Kill the child and wait for it, release the PM QoS request (idempotent)."""
        proc = self.proc
        if proc is not None and proc.returncode is None:
            self.figures_["alive_at_stop"] = proc.poll() is None
            self.figures_["cpu_s"] = _cpu_seconds(proc.pid)
            proc.kill()
            proc.wait()
        if proc is not None:
            for stream in (proc.stdout, proc.stderr):
                if stream is not None:
                    stream.close()
        if self.dma_fd is not None:
            os.close(self.dma_fd)
            self.dma_fd = None

    def figures(self) -> dict[str, object]:
        """Whether it ran (``ran``; ``setting``: why not), its pid, scheduler, CPUs, the CPU time it
        burnt [s] and the PM QoS request."""
        return {"setting": self.why, "ran": self.proc is not None, **self.figures_}


def start_keeper(rt: RuntimeConfig, cpu: int | None, option: str) -> CpuKeeper:
    """The process's keeper (:func:`keeper_setting`), started."""
    keeper = CpuKeeper(*keeper_setting(rt, cpu, option))
    keeper.start()
    return keeper


def hold_dma_latency() -> tuple[int | None, str]:
    """Open ``/dev/cpu_dma_latency`` and write a 0 µs request (held while the file is open); (the
    descriptor or None, what happened)."""
    try:
        fd = os.open(DMA_LATENCY, os.O_WRONLY | os.O_CLOEXEC)
    except OSError as exc:
        return None, f"not held ({DMA_LATENCY}: {exc.strerror})"
    try:
        os.write(fd, struct.pack("=i", 0))
    except OSError as exc:
        os.close(fd)
        return None, f"not held ({DMA_LATENCY}: {exc.strerror})"
    return fd, "0 µs held"


def _scheduler(pid: int) -> str:
    names = {getattr(os, n): n for n in ("SCHED_OTHER", "SCHED_IDLE", "SCHED_BATCH",
                                         "SCHED_FIFO", "SCHED_RR") if hasattr(os, n)}
    policy = os.sched_getscheduler(pid)
    return names.get(policy, str(policy))


def _cpu_seconds(pid: int) -> float | None:
    """User + system CPU time of ``pid`` so far [s] (from /proc; None where unreadable)."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as fh:
            fields = fh.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return None
