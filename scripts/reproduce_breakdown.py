"""Where ``anchorwbc reproduce --no-extras`` spends its CPU time, per campaign kind.

Runs a sample of each campaign's trials in this process (the runner's own per-trial path:
:func:`~anchorwbc.experiments.runner.execute_trial` of
:func:`~anchorwbc.experiments.trials.run_trial`, then the row written to a scratch
:class:`~anchorwbc.experiments.store.ResultStore`), splits each trial's CPU time into phases
by the CPU time (``time.process_time``) spent in the functions that make them (wrapped with
timers while the sample runs; the wrappers cost ~1 us per call), and scales the per-trial figures by
the full plan's run counts.  The trials are the reproduce campaigns' own (same trees, same
draws, the first ``--sample`` trial indices, cycling through the controllers).

Usage::

    python scripts/reproduce_breakdown.py --sample 3            # table on stdout
    python scripts/reproduce_breakdown.py --sample 3 --json b.json

Process start-up (spawn + imports + numba cache load) is measured separately, by timing
``python -c "import anchorwbc.experiments.trials; from anchorwbc import kernels;
kernels.warmup()"`` in a child process.
"""

from __future__ import annotations

import argparse
import functools
import json
import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from anchorwbc import kernels, simulation
from anchorwbc.estimation import NoisyEstimator, ReferenceCodeNoise
from anchorwbc.experiments import scenarios as scenarios_module
from anchorwbc.experiments import trials as trials_module
from anchorwbc.experiments.runner import execute_trial
from anchorwbc.experiments.runner import trials as runner_trials
from anchorwbc.experiments.store import ResultStore
from anchorwbc.experiments.studies.campaign import campaign_meta, campaign_specs, campaign_tree
from anchorwbc.experiments.studies.reproduce import DEFAULT_SEED, FULL_PLAN, REPRODUCE_CONTROLLERS
from anchorwbc.experiments.trials import run_trial
from anchorwbc.planning.reference import WalkReference
from anchorwbc.scenarios import stand as stand_module
from anchorwbc.scenarios import walk as walk_module


class Timers:
    """CPU seconds (``time.process_time``) accumulated per phase by wrapped callables."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}
        self._undo: list[tuple[object, str, object]] = []

    def wrap(self, phase: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        """``fn`` timed into ``phase`` (the phases' functions do not call one another)."""
        seconds = self.seconds
        seconds.setdefault(phase, 0.0)

        @functools.wraps(fn)
        def timed(*args: Any, **kwargs: Any) -> Any:
            start = time.process_time()
            try:
                return fn(*args, **kwargs)
            finally:
                seconds[phase] += time.process_time() - start
        return timed

    def patch(self, phase: str, owner: object, name: str) -> None:
        """Replace ``owner.name`` (a module's function, a class's method) by its timed form."""
        original = getattr(owner, name)
        self._undo.append((owner, name, original))
        setattr(owner, name, self.wrap(phase, original))

    def patch_result(self, phase: str, owner: object, name: str,
                     methods: dict[str, str]) -> None:
        """Time ``owner.name`` into ``phase`` and each made object's ``methods`` (method name
        -> phase) on the object itself (the class is left alone)."""
        original = getattr(owner, name)
        timers = self

        def made(*args: Any, **kwargs: Any) -> Any:
            obj = original(*args, **kwargs)
            for method, method_phase in methods.items():
                setattr(obj, method, timers.wrap(method_phase, getattr(obj, method)))
            return obj
        self._undo.append((owner, name, original))
        setattr(owner, name, self.wrap(phase, made))

    def restore(self) -> None:
        for owner, name, original in reversed(self._undo):
            setattr(owner, name, original)
        self._undo.clear()


def instrument(timers: Timers) -> None:
    """Wrap the functions of each phase of a trial (world and controller methods per object,
    so that their class is not changed)."""
    loop = {"step": "world steps", "state": "world state read"}
    for module in (walk_module, stand_module):
        timers.patch_result("world build (MuJoCo model)", module, "make_world", loop)
        timers.patch_result("nominal model + controller", module, "make_controller",
                            {"step": "controller steps"})
        timers.patch("nominal model + controller", module, "NominalModel")
        timers.patch("robots (description)", module, "run_robots")
    timers.patch("planner", walk_module, "plan_walk")
    timers.patch("reference", WalkReference, "__call__")
    timers.patch("reference", stand_module.StandReference, "__call__")
    timers.patch("recorder (log rows)", simulation, "_record")
    timers.patch("fall check", simulation, "fall_reason")
    for estimator in (NoisyEstimator, ReferenceCodeNoise):
        if "__call__" in vars(estimator):  # a subclass's own (else its base's, timed once)
            timers.patch("estimator", estimator, "__call__")
    timers.patch("config (tree from dict)", trials_module, "tree_from_dict")
    timers.patch("metrics + certificates", scenarios_module, "run_metrics")
    timers.patch("metrics + certificates", scenarios_module, "_series")
    timers.patch("row encoding", runner_trials, "_result_row")
    timers.patch("store write", ResultStore, "record_trial")


def _samples(sample: int, kinds: list[str] | None = None) -> list[tuple[str, int, list]]:
    out = []
    for plan in FULL_PLAN:
        if kinds and plan.scenario not in kinds:
            continue
        tree = campaign_tree(plan.scenario, REPRODUCE_CONTROLLERS)
        meta = campaign_meta(plan.scenario, plan.trials, REPRODUCE_CONTROLLERS, DEFAULT_SEED,
                             tree=tree)
        specs = campaign_specs(meta, tree)
        n = min(sample, plan.trials) * len(REPRODUCE_CONTROLLERS)
        by_trial = sorted(specs, key=lambda s: (s.trial, s.controller))
        out.append((plan.scenario, plan.trials * len(REPRODUCE_CONTROLLERS), by_trial[:n]))
    return out


def startup_seconds() -> tuple[float, float]:
    """(wall, child CPU) seconds of a fresh interpreter importing the worker's modules and
    loading the compiled kernels (what each spawned worker does once)."""
    code = ("import anchorwbc.experiments.trials; from anchorwbc import kernels; "
            "kernels.warmup()")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def measure(sample: int, only: list[str] | None = None) -> dict:
    """Per-kind CPU seconds per run, by phase, for ``sample`` trials of each controller."""
    kernels.warmup()  # numba: loaded before the clock starts
    kinds = {}
    with tempfile.TemporaryDirectory() as tmp, ResultStore(Path(tmp) / "b.sqlite") as store:
        for scenario, runs, specs in _samples(sample, only):
            meta = campaign_meta(scenario, 1, REPRODUCE_CONTROLLERS, DEFAULT_SEED,
                                 tree=campaign_tree(scenario, REPRODUCE_CONTROLLERS))
            store.register_campaign(meta.campaign_id, scenario, meta.seed, meta.n_trials,
                                    meta.controllers, meta.config)
            run_trial(specs[0])  # first call of a kind: lazy imports, caches (not counted)
            timers = Timers()
            instrument(timers)
            try:
                cpu0 = time.process_time()
                for spec in specs:
                    row = execute_trial(run_trial, spec, catch_all=False)
                    row["campaign_id"] = meta.campaign_id
                    store.record_trial(row)
                cpu = time.process_time() - cpu0
            finally:
                timers.restore()
            phases = dict(timers.seconds)
            phases["other"] = max(cpu - sum(phases.values()), 0.0)
            n = len(specs)
            kinds[scenario] = {"runs": runs, "sampled": n, "cpu_per_run_s": cpu / n,
                               "phases_per_run_s": {k: v / n for k, v in phases.items()}}
            print(f"{scenario}: {n} runs, {cpu / n:.2f} CPU s/run", file=sys.stderr)
    return kinds


def table(kinds: dict, startup: tuple[float, float], workers: int, pools: int = 1) -> str:
    """Markdown table: CPU s per run by phase per kind, totals scaled by run counts;
    ``pools``: worker pools started (1: ``reproduce`` since one pool runs every campaign;
    one per campaign before)."""
    phases = list(next(iter(kinds.values()))["phases_per_run_s"])
    head = "| phase | " + " | ".join(kinds) + " | full plan CPU s | share |"
    rule = "|" + "---|" * (len(kinds) + 3)
    totals = {p: sum(k["runs"] * k["phases_per_run_s"][p] for k in kinds.values())
              for p in phases}
    grand = sum(totals.values())
    rows = [head, rule]
    for p in sorted(phases, key=lambda p: -totals[p]):
        cells = " | ".join(f"{k['phases_per_run_s'][p]:.3f}" for k in kinds.values())
        rows.append(f"| {p} | {cells} | {totals[p]:.0f} | {100 * totals[p] / grand:.1f} % |")
    cells = " | ".join(f"**{k['cpu_per_run_s']:.3f}**" for k in kinds.values())
    rows.append(f"| **CPU s per run** | {cells} | **{grand:.0f}** | 100 % |")
    rows.append("| runs | " + " | ".join(str(k["runs"]) for k in kinds.values())
                + f" | {sum(k['runs'] for k in kinds.values())} | |")
    rows.append("")
    rows.append(f"Worker start-up (fresh interpreter, imports, numba cache load): "
                f"{startup[1]:.1f} CPU s ({startup[0]:.1f} s wall), x {workers} workers x "
                f"{pools} pools = {startup[1] * workers * pools:.0f} CPU s.")
    ideal = (grand + startup[1] * workers * pools) / workers
    rows.append(f"Projected wall time with {workers} workers on idle cores: "
                f"{ideal / 60:.1f} min (perfect split; the slowest worker's tail not included).")
    return "\n".join(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sample", type=int, default=3, help="trials per kind (x3 controllers)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--pools", type=int, default=1,
                        help="worker pools started (1; 7 before one pool ran them all)")
    parser.add_argument("--kinds", help="comma-separated campaign kinds (default: all)")
    parser.add_argument("--json", type=Path, help="also write the figures here")
    args = parser.parse_args()
    startup = startup_seconds()
    kinds = measure(args.sample, args.kinds.split(",") if args.kinds else None)
    print(table(kinds, startup, args.workers, args.pools))
    if args.json:
        args.json.write_text(json.dumps({"startup_wall_cpu_s": startup, "kinds": kinds},
                                        indent=1))


if __name__ == "__main__":
    main()
