"""Timing benchmark of the whole-body controllers (``anchorwbc bench``).

For each controller the walking plan of the tree's gait (default: the default plan,
:func:`anchorwbc.scenarios.walk.build_walk`) is run closed loop with the QP at 1 kHz (the
bench's own default of ``controllers.<name>.control_rate``) and the world at 1 kHz.  The
first ``warmup`` seconds of simulated time (default 0.5 s: imports, first QP builds,
caches) are run but discarded; the next ``seconds`` (default 6 s = 6000 control steps,
enough for stable p99 figures: the p99 then rests on 60 samples) are measured.  Per control
step we record the controller's own split (``controller.timing``: ``model_us``, ``assembly_us``,
``solve_us``, ``step_us``), the wall time of the world step (``world.step(tau, 1)``) and of
the planner reference, and derive

* *Python glue* = step − model − solve (everything of the step that is neither MuJoCo's
  model terms nor the QP solver: QP assembly in NumPy, references, bookkeeping), and
* the closed-loop *real-time factor* = simulated time / wall time of the loop (state
  read-out incl. foot contacts, planner reference, controller step, world step; the fall
  check every 100 steps is not timed).

Everything is measured through the public API only (``controller.step`` and its
``timing``), so the figures follow whatever the controllers' hot path currently is.

With ``peer="tsid"`` the standard controller's states (q, v and its reference) are
recorded during its run and replayed, interleaved step by step in the same process,
through a fresh standard controller and through the same QP formulated in TSID
(:mod:`anchorwbc.peers.tsid_peer`); the ratio of the two step medians is reported.
"""

from __future__ import annotations

import gc
import os
import platform
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from anchorwbc.config.tree import Layer, RunConfig
from anchorwbc.config.types import NonNegative, Positive
from anchorwbc.controllers.base import ControlReference
from anchorwbc.experiments.store import collect_versions
from anchorwbc.scenarios.walk import WalkOptions, build_walk
from anchorwbc.simulation import FallCriteria, fall_reason
from anchorwbc.timing import percentile_header, percentile_row, percentiles

PHASES = ("model_us", "assembly_us", "solve_us", "step_us")
VERSION_PACKAGES = ("numpy", "scipy", "mujoco", "daqp", "proxsuite", "anchorwbc", "tsid",
                    "libtsid", "pin", "eiquadprog")


PEERS = ("tsid",)


@dataclass
class BenchOptions:
    """What ``anchorwbc bench`` measures (section ``scenario`` of its tree).  The rates are
    the tree's: ``controllers.<name>.control_rate`` (the bench's own default: 1 kHz) and
    ``world.rate``."""

    seconds: Positive = 6.0  # measured simulated time per controller [s]
    warmup: NonNegative = 0.5  # discarded simulated time before measuring [s]


def bench_tree(controllers: Sequence[str] = ("proposed", "standard"),
               layers: Sequence[Layer] = (), **options: float) -> RunConfig:
    """The benchmark's resolved tree (Python API; ``options`` are :class:`BenchOptions`
    fields, e.g. ``bench_tree(seconds=0.3)``)."""
    from anchorwbc.config import resolve_command  # noqa: PLC0415

    extra = [Layer("bench options", {"scenario": options})] if options else []
    return resolve_command("bench", list(controllers), [*layers, *extra])


@dataclass
class RecordedState:
    """One control step of a closed-loop run: what the controller saw and was asked."""

    q: np.ndarray
    v: np.ndarray
    t: float
    ref: ControlReference


@dataclass
class ControllerRun:
    """Per-step timings [µs] of one controller's closed-loop run."""

    name: str
    samples: dict[str, np.ndarray]
    simulated_s: float
    loop_wall_s: float
    steps: int
    qp_failures: int
    fell: bool
    fall_reason: str | None
    states: list[RecordedState] = field(default_factory=list)
    # the solver's warm-start counters over the whole run (warm-up included)
    warm_start: dict[str, int] = field(default_factory=dict)

    @property
    def realtime_factor(self) -> float:
        return self.simulated_s / self.loop_wall_s if self.loop_wall_s > 0 else float("nan")


def run_controller(name: str, config: RunConfig, record: bool = False,
                   progress: Callable[[str], None] | None = None) -> ControllerRun:
    """Closed-loop run of one controller of the tree on its walking plan, timed per step."""
    walk = replace(config.for_controller(name), scenario=WalkOptions())
    options: BenchOptions = config.scenario
    world, controller, _plan, _lip, _gait, reference = build_walk(walk)
    dt_world = float(world.model.opt.timestep)
    substeps = max(1, int(round(controller.control_dt / dt_world)))
    dt_control = substeps * dt_world
    n_warm = int(round(options.warmup / dt_control))
    n_meas = int(round(options.seconds / dt_control))
    state = world.state()
    controller.reset(state.q, state.v, state.t)
    keys = (*PHASES, "world_step_us", "state_us", "reference_us", "loop_us")
    buf = {k: np.full(n_meas, np.nan) for k in keys}
    criteria = FallCriteria.for_robot(world.robot)
    states: list[RecordedState] = []
    fell, reason, failures, k = False, None, 0, 0
    clock = time.perf_counter
    for i in range(n_warm + n_meas):
        t0 = clock()
        state = world.state()
        ts = clock()
        ref = reference(state.t, state)
        t1 = clock()
        out = controller.step(state.q, state.v, state.t, ref)
        t2 = clock()
        world.step(out.tau, substeps)
        t3 = clock()
        if i >= n_warm:
            timing = controller.timing
            for p in PHASES:
                buf[p][k] = timing[p]
            buf["world_step_us"][k] = (t3 - t2) * 1e6 / substeps
            buf["state_us"][k] = (ts - t0) * 1e6
            buf["reference_us"][k] = (t1 - ts) * 1e6
            buf["loop_us"][k] = (t3 - t0) * 1e6
            failures += int(out.fallback)
            k += 1
            if record:
                states.append(RecordedState(state.q, state.v, state.t, ref))
        if not out.ok:
            fell, reason = True, f"controller failure: {out.status}"
            break
        if i % 100 == 99:
            reason = fall_reason(world, criteria)
            if reason is not None:
                fell = True
                break
    samples = {key: val[:k] for key, val in buf.items()}
    warm = controller.counters()
    samples["glue_us"] = samples["step_us"] - samples["model_us"] - samples["solve_us"]
    if progress is not None:
        progress(f"{name}: {k} steps measured" + (f" (fell: {reason})" if fell else ""))
    return ControllerRun(name, samples, k * dt_control, float(np.sum(samples["loop_us"])) * 1e-6,
                         k, failures, fell, reason, states, warm)


def controller_summary(run: ControllerRun) -> dict:
    """The JSON entry of one controller (percentiles in µs, see :func:`run_bench`)."""
    s = run.samples
    out: dict = {k: percentiles(s[k]) for k in (*PHASES, "world_step_us", "glue_us",
                                                 "state_us", "reference_us", "loop_us")}
    step_med = out["step_us"]["median"]
    out["glue_fraction"] = out["glue_us"]["median"] / step_med if step_med > 0 else float("nan")
    out["realtime_factor_1khz"] = run.realtime_factor
    out["steps"] = run.steps
    out["simulated_s"] = run.simulated_s
    out["qp_failures"] = run.qp_failures
    out["fell"] = run.fell
    out["fall_reason"] = run.fall_reason
    out["warm_start"] = run.warm_start
    return out


def machine_info() -> dict:
    """CPU model, core counts, Python and platform of this machine."""
    cpu = platform.processor() or "unknown"
    physical: set[tuple[str, str]] = set()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            phys, core = "0", None
            for line in fh:
                key, _, value = line.partition(":")
                key, value = key.strip(), value.strip()
                if key == "model name":
                    cpu = value
                elif key == "physical id":
                    phys = value
                elif key == "core id":
                    core = value
                elif not key and core is not None:
                    physical.add((phys, core))
                    core = None
            if core is not None:
                physical.add((phys, core))
    except OSError:
        pass
    affinity = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None
    return {
        "cpu": cpu,
        "logical_cores": os.cpu_count(),
        "physical_cores": len(physical) or None,
        "usable_cores": affinity,
        "python": platform.python_version(),
        "platform": platform.platform(),
        "openblas_coretype": os.environ.get("OPENBLAS_CORETYPE"),
        "openblas_num_threads": os.environ.get("OPENBLAS_NUM_THREADS"),
        "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
    }


def package_versions() -> dict[str, str | None]:
    """Installed versions of the packages on the timed path (None when absent)."""
    versions = collect_versions(VERSION_PACKAGES)
    versions.pop("python", None)  # reported with the machine
    return versions


def run_bench(config: RunConfig, peer: str | None = None,
              progress: Callable[[str], None] | None = None) -> dict:
    """Run the benchmark of a resolved tree (:func:`bench_tree`); returns the JSON-ready
    result.

    Shape: ``{"machine": {...}, "versions": {...}, "config": {the tree}, "controllers":
    {name: {"step_us": {"median", "p90", "p99"}, "solve_us": ..., "model_us": ...,
    "assembly_us": ..., "world_step_us": ..., "glue_us": ..., "realtime_factor_1khz": ...,
    ...}}, "peer": {"tsid": {"step_us": ..., "ratio_standard_over_tsid": ..., ...}}}`` (the
    ``peer`` entry only with ``peer="tsid"``, which replays the ``standard`` controller's
    states with its section of the tree).  Raises
    :class:`~anchorwbc.peers.PeerUnavailable` before running anything when the peer is
    requested but not installed."""
    if peer not in (None, *PEERS):
        raise ValueError(f"unknown peer {peer!r}; peers: {', '.join(PEERS)}")
    peer_mod = None
    if peer == "tsid":
        from anchorwbc.peers import tsid_peer  # noqa: PLC0415

        tsid_peer.require()
        peer_mod = tsid_peer
    result: dict = {"machine": machine_info(), "versions": package_versions(),
                    "config": config.to_dict(), "controllers": {}}
    runs: dict[str, ControllerRun] = {}
    for name in config.controller_names:
        record = peer_mod is not None and name == "standard"
        gc.collect()
        runs[name] = run_controller(name, config, record=record, progress=progress)
        result["controllers"][name] = controller_summary(runs[name])
    if peer_mod is not None:
        standard = config if "standard" in runs else bench_tree(
            ("standard",), [Layer("bench tree", {k: v for k, v in config.to_dict().items()
                                                 if k != "controllers"})])
        states = runs["standard"].states if "standard" in runs else run_controller(
            "standard", standard, record=True, progress=progress).states
        gc.collect()
        result["peer"] = {"tsid": peer_mod.compare(states, standard.controllers["standard"],
                                                   progress=progress)}
    return result


def _warm_start_line(counts: dict[str, int]) -> list[str]:
    total = sum(counts.values())
    if not total:
        return []
    return [f"  QP solves: {counts.get('warm_hits', 0)} from the previous active set, "
            f"{counts.get('corrected', 0)} after corrections, {counts.get('cold_solves', 0)} "
            f"cold ({100.0 * counts.get('cold_solves', 0) / total:.1f} %)"]


def format_report(result: dict) -> str:
    """Human-readable tables of :func:`run_bench`'s result."""
    m, cfg = result["machine"], result["config"]
    rates = sorted({c["control_rate"] for c in cfg["controllers"].values()})
    lines = [f"machine: {m['cpu']}, {m['logical_cores']} logical cores "
             f"({m['physical_cores']} physical, {m['usable_cores']} usable), "
             f"Python {m['python']}, {m['platform']}"
             + (f", OPENBLAS_CORETYPE={m['openblas_coretype']}" if m["openblas_coretype"]
                else "")
             + (f", OPENBLAS_NUM_THREADS={m['openblas_num_threads']}"
                if m["openblas_num_threads"] else "")
             + (", load average at start " + "/".join(f"{x:.2f}" for x in m["load_average"])
                if m["load_average"] else ""),
             "versions: " + ", ".join(f"{k} {v}" for k, v in result["versions"].items()
                                      if v is not None),
             f"run: walking plan of the tree, control {'/'.join(f'{r:g}' for r in rates)} Hz, "
             f"world {cfg['world']['rate']:g} Hz, {cfg['scenario']['warmup']:g} s warm-up "
             f"discarded, {cfg['scenario']['seconds']:g} s measured per controller"]
    header = percentile_header()
    for name, c in result["controllers"].items():
        lines += ["", f"{name} ({c['steps']} steps, {c['qp_failures']} QP failures"
                  + (f", FELL: {c['fall_reason']}" if c["fell"] else "") + ")", header,
                  percentile_row("model terms", c["model_us"]),
                  percentile_row("QP assembly/update", c["assembly_us"]),
                  percentile_row("QP solve", c["solve_us"]),
                  percentile_row("whole control step", c["step_us"]),
                  percentile_row("world step (1 ms)", c["world_step_us"]),
                  percentile_row("state read-out", c["state_us"]),
                  percentile_row("planner reference", c["reference_us"]),
                  percentile_row("whole loop", c["loop_us"]),
                  percentile_row("Python glue", c["glue_us"]),
                  f"  glue = step - model - solve: {c['glue_us']['median']:.1f} µs median, "
                  f"{100.0 * c['glue_fraction']:.0f} % of the step median",
                  f"  closed-loop real-time factor at 1 kHz: {c['realtime_factor_1khz']:.2f}",
                  *_warm_start_line(c.get("warm_start", {}))]
    peer = result.get("peer", {}).get("tsid")
    if peer is not None:
        from anchorwbc.peers.tsid_peer import format_comparison  # noqa: PLC0415

        lines += ["", *format_comparison(peer)]
    return "\n".join(lines)

