"""The options of the runtime commands (``robot``, ``serve``, ``loopback``): section
``runtime`` of their ``--config`` file and ``--set runtime.NAME=VALUE``.

The section is resolved next to the run's tree, not inside it: the scenario, robot, world,
estimator and controller come from the same tree as ``anchorwbc walk``/``stand`` (so that a
loopback run's ``summary.json`` carries the very tree of the in-process run), and these
options say how the two processes talk and keep time.  Every value is validated (exit 2, one
line naming ``runtime.NAME``) before anything starts.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Annotated, Any

from pydantic import Field, TypeAdapter, ValidationError

from anchorwbc.config.run_config import ConfigError, strict_json
from anchorwbc.runtime.motor import WatchdogClock
from anchorwbc.types import NonNegative, NonNegativeInt, Positive

DomainId = Annotated[int, Field(ge=0, le=232)]  # DDS domain ids (RTPS port mapping)
Priority = Annotated[int, Field(ge=0, le=99)]  # SCHED_FIFO priority, 0: normal scheduling
Probability = Annotated[float, Field(ge=0.0, lt=1.0)]
CpuIndex = Annotated[int, Field(ge=0)]
TopicPrefix = Annotated[str, Field(pattern=r"^[A-Za-z][A-Za-z0-9_]{0,63}$")]


@dataclass(frozen=True)
class RuntimeConfig:
    """How the robot and the controller processes talk and keep time (all times in s).

    Transport: ``domain`` (DDS domain id; a real robot's), ``topic_prefix`` (topics
    ``<prefix>_lowstate`` and ``<prefix>_lowcmd``).  Time: ``lockstep`` (no wall clock:
    the robot publishes a state and waits for the command answering it, so a run equals
    the in-process one), ``spin`` (busy-wait before each tick after sleeping),
    ``state_spin`` (the controller busy-takes from this long before each state's expected
    publication to this long after it, pinned only: :mod:`anchorwbc.runtime.poller`; 0,
    the default, waits on DDS),
    ``priority`` (SCHED_FIFO priority of both processes, 0 = the normal scheduler),
    ``robot_cpu``/``serve_cpu`` (pin a process to a CPU), ``keep_awake`` (each pinned
    process starts a SCHED_IDLE busy loop on its CPU so that the CPU never idles while the
    process sleeps -- on a VM an idle vCPU halts and the process wakes on cold caches --
    and holds ``/dev/cpu_dma_latency`` at 0 where it can; off by default because **it
    keeps each pinned CPU 100 % busy** for the run; ignored, with the reason in the
    figures, when the process is not pinned or in lock-step: :mod:`anchorwbc.runtime.keeper`),
    ``shared_clock`` (the robot's
    stamps are this host's CLOCK_MONOTONIC; false for a robot on another computer).

    Safety (the simulated robot): ``timeout`` (watchdog: no fresh command for this long ->
    damping mode kp = 0, kd = ``damping_kd`` [N m s/rad], τ_ff = 0), ``watchdog_clock``
    (``both``, the default: it trips when the commands have been silent for longer than
    ``timeout`` on the wall clock and on the simulated robot's own clock, so that a stall of
    the robot's own process does not count against the controller; ``wall`` or ``robot``:
    that clock alone: :mod:`anchorwbc.runtime.motor`), ``recover`` (leave
    damping when fresh commands return; default: damping holds), ``end_after_damping``
    (the simulated robot ends its run this long, simulated, after entering damping),
    ``latency_ticks`` (world ticks between a command's arrival and its use).

    Start and stop: ``connect_timeout`` (each side waits this long for the other),
    ``state_timeout`` (the controller exits non-zero when the state stream stops this
    long), ``lockstep_timeout`` (the lock-stepped robot's wait for a command),
    ``discovery`` (how long a starting process looks for another one on its topic),
    ``warmup`` (the controller runs its QPs on the first state before it starts).

    Faults (tests and demonstrations): ``fault_drop`` (probability that the controller
    does not send a command, drawn with ``fault_seed``), ``fault_stall_at`` (robot time at
    which one controller step takes ``fault_stall`` longer)."""

    domain: DomainId = 0
    topic_prefix: TopicPrefix = "anchorwbc"
    lockstep: bool = False
    spin: NonNegative = 0.0002
    state_spin: NonNegative = 0.0  # off: no gain measured here (docs/runtime.md)
    priority: Priority = 0
    robot_cpu: CpuIndex | None = None
    serve_cpu: CpuIndex | None = None
    keep_awake: bool = False  # off: it burns the pinned CPUs (docs/runtime.md)
    shared_clock: bool = True
    timeout: Positive = 0.010
    damping_kd: NonNegative = 10.0  # N m s/rad
    watchdog_clock: WatchdogClock = "both"
    recover: bool = False
    end_after_damping: Positive = 2.0
    latency_ticks: NonNegativeInt = 0
    connect_timeout: Positive = 60.0
    state_timeout: Positive = 0.5
    lockstep_timeout: Positive = 30.0
    discovery: Positive = 0.5
    warmup: bool = True
    fault_drop: Probability = 0.0
    fault_stall_at: NonNegative | None = None
    fault_stall: Positive = 0.020
    fault_seed: NonNegativeInt = 0

    @property
    def state_topic(self) -> str:
        return f"{self.topic_prefix}_lowstate"

    @property
    def command_topic(self) -> str:
        return f"{self.topic_prefix}_lowcmd"

    def to_dict(self) -> dict[str, Any]:
        return strict_json(dataclasses.asdict(self))


class RuntimeFailure(Exception):
    """A runtime process cannot go on (the other side is gone, another controller holds the
    topic, ...): its command exits 1 with this one-line message."""


_ADAPTER = TypeAdapter(RuntimeConfig)
_FIELDS = tuple(f.name for f in dataclasses.fields(RuntimeConfig))


def resolve_runtime(layers: Sequence[tuple[str, Mapping[str, Any]]]) -> RuntimeConfig:
    """The section from ``(source, values)`` layers applied in order over the defaults.

    Raises:
        ~anchorwbc.config.run_config.ConfigError: an unknown option, a wrong type or range, or a
            non-finite number (one line naming ``runtime.NAME`` and the layer)."""
    values: dict[str, Any] = {}
    for source, layer in layers:
        if not isinstance(layer, Mapping):
            raise ConfigError(f"runtime = {layer!r}: expected a mapping of options ({source})")
        for key, value in layer.items():
            if key not in _FIELDS:
                raise ConfigError(f"runtime.{key}: unknown option ({source}); options of "
                                  f"runtime: {', '.join(_FIELDS)}")
            if isinstance(value, float) and not math.isfinite(value):
                raise ConfigError(f"runtime.{key} = {value}: must be a finite number "
                                  f"({source})")
            values[key] = value
    try:
        return _ADAPTER.validate_python(values)
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = ".".join(str(p) for p in ("runtime", *err["loc"][:1]))
        raise ConfigError(f"{loc} = {err.get('input')!r}: {err['msg'].rstrip('.')}") from None
