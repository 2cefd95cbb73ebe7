"""How ``serve`` waits for the robot's next state: a DDS wait, or a short spin around the
state's expected publication.

The robot publishes a state at the start of every control period, at absolute deadlines
(:class:`~anchorwbc.runtime.clock.Pacer`), so the controller knows when the next one is due:
one period after the last one's stamp.  Blocking in a DDS WaitSet until it arrives costs a
wake-up (a futex, the scheduler, and on a VM the idle vCPU's halt and the host waking it:
tens to hundreds of microseconds), after which the controller runs on cold caches.  With a
spin (``state_spin`` = s > 0 in
:class:`~anchorwbc.runtime.options.RuntimeConfig`) :class:`StatePoller` instead waits on DDS
only until s before the expected publication (a state arriving earlier still wakes it),
then busy-takes (:meth:`StatePoller.poll`; an empty take costs ~2 µs here) until the
state is there or s after the expected publication; a state still missing
then (the robot late) is waited for on DDS as without the spin.  So the spin is bounded: at
most 2 s per period.

The spin is used only where it cannot starve the robot: the controller pinned to a CPU of
its own (``runtime.serve_cpu`` set, and not ``runtime.robot_cpu``).  Unpinned, a spinning
SCHED_FIFO controller could hold the very CPU the robot (same priority) needs, so it waits
on DDS as before (:func:`spin_setting` says why in the figures).  Lock-step runs do not spin
(there is no period to expect).

The spin is no cure for the cold caches after an idle vCPU's halt: spun through most of
the period, a SCHED_FIFO controller exceeds the kernel's real-time budget
(``/proc/sys/kernel/sched_rt_runtime_us``) and is throttled for tens of milliseconds.
That is what ``runtime.keep_awake`` (:mod:`.keeper`) is for.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from anchorwbc.runtime.clock import now_ns
from anchorwbc.runtime.options import RuntimeConfig

if TYPE_CHECKING:  # the endpoint needs cyclonedds; this module does not
    from anchorwbc.runtime.transport import Endpoint


def spin_setting(rt: RuntimeConfig) -> tuple[int, str]:
    """The spin [ns] ``serve`` uses (0: none) and why, from the runtime options."""
    if rt.state_spin <= 0:
        return 0, "off (runtime.state_spin = 0)"
    if rt.lockstep:
        return 0, "off (lock-step)"
    if rt.serve_cpu is None:
        return 0, "off: the controller is not pinned (runtime.serve_cpu unset)"
    if rt.serve_cpu == rt.robot_cpu:
        return 0, f"off: the robot is pinned to the controller's CPU {rt.serve_cpu}"
    return int(round(rt.state_spin * 1e9)), (f"{rt.state_spin * 1e6:g} µs around each "
                                             f"expected state, CPU {rt.serve_cpu}")


@dataclass
class SpinCounts:
    """What the spin did: states found while spinning, states that arrived before it
    started (a DDS wait woke), windows that ended without a state (then a DDS wait), and
    the total time spent spinning [ns]."""

    found: int = 0
    early: int = 0
    fallbacks: int = 0
    spun_ns: int = 0

    def figures(self, spin_ns: int, why: str) -> dict[str, object]:
        n = self.found + self.early + self.fallbacks
        return {"setting": why, "spin_us": spin_ns * 1e-3, "found_spinning": self.found,
                "arrived_before": self.early, "fallbacks": self.fallbacks,
                "mean_spin_us": self.spun_ns / n * 1e-3 if n else None}


class StatePoller:
    """Waits for the next state on ``endpoint`` (module docstring); ``spin_ns`` 0 waits on
    DDS only."""

    def __init__(self, endpoint: Endpoint, spin_ns: int) -> None:
        """``endpoint``: anything with ``wait(ns) -> bool`` and ``take_bytes()``
        (:class:`~anchorwbc.runtime.transport.Endpoint`)."""
        self.endpoint, self.spin_ns = endpoint, int(spin_ns)
        self.counts = SpinCounts()

    def next(self, expected_ns: int | None, timeout_ns: int) -> tuple[int, bytes | None] | None:
        """(the clock [ns] when the state was seen, its bytes -- None for a notice that is
        not a sample), or None when nothing came for ``timeout_ns`` of waiting.
        ``expected_ns``: the next state's expected publication on this clock (None: not
        known yet, just wait)."""
        endpoint, spin = self.endpoint, self.spin_ns
        if spin and expected_ns is not None:
            counts = self.counts
            idle = expected_ns - spin - now_ns()
            if idle > 0 and endpoint.wait(idle):
                counts.early += 1
                return now_ns(), endpoint.take_bytes()
            t0 = now_ns()
            seen, data = self.poll(expected_ns + spin)
            counts.spun_ns += seen - t0
            if data is not None:
                counts.found += 1
                return seen, data
            counts.fallbacks += 1
        if not endpoint.wait(timeout_ns):
            return None
        return now_ns(), endpoint.take_bytes()

    def poll(self, until_ns: int) -> tuple[int, bytes | None]:
        """Busy-take until a valid sample is there or the clock passes ``until_ns`` (no
        wait: this process keeps its CPU); (the clock [ns] just before the take that found
        it, its bytes), or (the clock at the last take, None)."""
        take = self.endpoint.take_bytes
        while True:
            t = now_ns()
            data = take()
            if data is not None or t >= until_ns:
                return t, data
