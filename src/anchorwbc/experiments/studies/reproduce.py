"""Run every campaign of the paper's Sec. IV at the paper's counts, then write the report.

``anchorwbc reproduce --out DIR`` runs, for the three controllers ``proposed``, ``passive``
and ``standard`` (paired: trial i has the same draw for each), into ``DIR/results.sqlite``:

=========== ====== ==============================================
scenario    trials paper
=========== ====== ==============================================
stand       1      Fig. 3
stand_push  1      Fig. 4
high_com    4      Table III, Fig. 5 (one trial per CoM height)
noise       30     Table I (6 levels x 5 noise seeds)
push        100    Table II
model_error 100    Table II
terrain     100    Table II
=========== ====== ==============================================

and then ``DIR/report.md``. Campaign ids do not depend on the trial count, so ``--quick``
(4 trials per Table II scenario, one seed per noise level) runs a prefix of the full
campaigns: a later full run into the same directory reuses those trials. Re-running resumes
(recorded trials are skipped).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from anchorwbc.config import Layer, RunConfig
from anchorwbc.experiments.report import write_report
from anchorwbc.experiments.runner.outcome import CampaignInterrupted, CampaignSummary
from anchorwbc.experiments.runner.progress import format_duration
from anchorwbc.experiments.store import ResultStore
from anchorwbc.experiments.studies.campaign import (
    campaign_meta,
    campaign_tree,
    format_summary,
    run_scenario_campaigns,
)
from anchorwbc.experiments.studies.reproduce_extras import estimate_extras_seconds, run_extras

__all__ = [
    "DEFAULT_SEED",
    "FULL_PLAN",
    "POOL_STARTUP_S",
    "QUICK_PLAN",
    "REPRODUCE_CONTROLLERS",
    "SECONDS_PER_TRIAL",
    "CampaignPlan",
    "estimate_seconds",
    "measured_seconds",
    "plan_for",
    "remaining_trials",
    "reproduce",
]

DEFAULT_SEED = 2021
DB_NAME = "results.sqlite"
REPRODUCE_CONTROLLERS = ("proposed", "passive", "standard")
DEFAULT_N_CONTROLLERS = len(REPRODUCE_CONTROLLERS)


@dataclass(frozen=True)
class CampaignPlan:
    """One campaign of the reproduction: scenario and number of trials."""

    scenario: str
    trials: int


#: Cheapest first, so that the figures exist early and an interruption loses little.
FULL_PLAN = (
    CampaignPlan("stand", 1),
    CampaignPlan("stand_push", 1),
    CampaignPlan("high_com", 4),
    CampaignPlan("noise", 30),
    CampaignPlan("push", 100),
    CampaignPlan("model_error", 100),
    CampaignPlan("terrain", 100),
)
QUICK_TABLE_II_TRIALS = 4
QUICK_PLAN = tuple(
    CampaignPlan(p.scenario, QUICK_TABLE_II_TRIALS)
    if p.scenario in ("push", "model_error", "terrain")
    else CampaignPlan(p.scenario, 6 if p.scenario == "noise" else p.trials)
    for p in FULL_PLAN
)

#: Wall time of one trial of one controller [s] on the 2-core dev machine with 2 workers
#: running concurrently (mean per-trial wall times of the full run of 2026-12-15, rounded
#: up; pool start-up not included). Used for the estimate unless the result file already
#: holds at least ``MIN_MEASURED_ROWS`` measured trials of the scenario.
SECONDS_PER_TRIAL = {
    "stand": 1.0,
    "stand_push": 1.0,
    "high_com": 1.0,
    "noise": 1.4,
    "push": 1.4,
    "model_error": 1.0,
    "terrain": 2.4,
}
MIN_MEASURED_ROWS = 4
#: Wall time [s] of a worker pool's start-up (spawning the workers, importing MuJoCo, loading
#: the compiled kernels); one pool runs all of reproduce's campaigns.
POOL_STARTUP_S = 3.0


def plan_for(quick: bool) -> tuple[CampaignPlan, ...]:
    """The quick (smoke) or full (paper counts) campaign plan."""
    return QUICK_PLAN if quick else FULL_PLAN


def remaining_trials(db: Path, plan: CampaignPlan, controllers: Sequence[str],
                     seed: int, tree: RunConfig | None = None) -> int:
    """Trials of ``plan`` (all controllers) not yet recorded in ``db`` (campaign of ``tree``,
    default: the scenario's default tree)."""
    total = plan.trials * len(controllers)
    if not db.is_file():
        return total
    if tree is None:
        tree = campaign_tree(plan.scenario, controllers)
    meta = campaign_meta(plan.scenario, plan.trials, controllers, seed, tree=tree)
    with ResultStore(db, readonly=True) as store:
        done = store.done_keys(meta.campaign_id)
    wanted = {(c, i) for c in controllers for i in range(plan.trials)}
    return len(wanted - done)


def measured_seconds(db: Path, scenario: str) -> float | None:
    """Mean wall time of the finished trials of ``scenario`` already in ``db`` (if enough)."""
    if not db.is_file():
        return None
    with ResultStore(db, readonly=True) as store:
        walls = [r["wall_time_s"] for r in store.trials(scenario=scenario)
                 if r["error"] is None and r["wall_time_s"] is not None]
    return sum(walls) / len(walls) if len(walls) >= MIN_MEASURED_ROWS else None


def estimate_seconds(remaining: int, scenario: str, workers: int,
                     per_trial: float | None = None, startup: bool = True) -> float:
    """Expected wall time of ``remaining`` trials of ``scenario`` with ``workers`` workers
    (``per_trial`` [s] defaults to :data:`SECONDS_PER_TRIAL`; ``startup``: plus a pool's
    start-up, :data:`POOL_STARTUP_S`, when ``workers > 1``)."""
    if remaining == 0:
        return 0.0
    if per_trial is None:
        per_trial = SECONDS_PER_TRIAL.get(scenario, 5.0)
    parallel = min(workers, remaining)
    pool = POOL_STARTUP_S if startup and workers > 1 else 0.0
    return remaining * per_trial / parallel + pool


def _print_estimate(todo: Sequence[tuple[CampaignPlan, int]], workers: int, db: Path,
                    stream: TextIO) -> float:
    total = 0.0
    print(f"reproduce: {len(todo)} campaigns into {db}, workers={workers}", file=stream)
    for plan, remaining in todo:
        measured = measured_seconds(db, plan.scenario) if remaining else None
        per_trial = measured if measured is not None else SECONDS_PER_TRIAL.get(plan.scenario)
        secs = estimate_seconds(remaining, plan.scenario, workers, per_trial, startup=False)
        total += secs
        source = "measured" if measured is not None else "table"
        print(f"  {plan.scenario:<12} {plan.trials:>4} trials x {DEFAULT_N_CONTROLLERS} "
              f"controllers, {remaining:>4} runs to do at ~{per_trial or 5.0:.1f} s "
              f"({source}): ~{format_duration(secs)}", file=stream)
    if workers > 1 and any(remaining for _, remaining in todo):
        total += POOL_STARTUP_S  # one pool runs every campaign
    print(f"expected wall time ~{format_duration(total)}", file=stream)
    return total


def reproduce(out: str | Path, workers: int = 2, quick: bool = False,
              seed: int = DEFAULT_SEED, backend: str = "local", ray_address: str | None = None,
              progress: bool = True, stream: TextIO | None = None,
              layers: Sequence[Layer] = (), extras: bool = True) -> Path:
    """Run (or resume) all campaigns of the plan into ``out/results.sqlite`` (through one
    worker pool, in the plan's order: one start-up, and no idle worker between two
    campaigns), then the margins and the ablation (:mod:`.reproduce_extras`;
    ``extras=False`` skips them), then write ``out/report.md``. Returns the report path.

    ``layers`` (``--config``, ``--set``) apply to every campaign's tree; they are checked
    against every campaign before anything runs.

    Raises:
        ~anchorwbc.experiments.runner.outcome.CampaignInterrupted: Ctrl-C / SIGTERM (re-run the same
            command to resume).
    """
    stream = stream if stream is not None else sys.stderr
    controllers = REPRODUCE_CONTROLLERS
    plan = plan_for(quick)
    trees = {p.scenario: campaign_tree(p.scenario, controllers, layers) for p in plan}
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    db = out / DB_NAME
    todo = [(p, remaining_trials(db, p, controllers, seed, tree=trees[p.scenario]))
            for p in plan]
    total = _print_estimate(todo, workers, db, stream)
    if extras:
        extra_s = estimate_extras_seconds(quick, workers)
        print(f"  margins and ablation: ~{format_duration(extra_s)} if none is recorded yet; "
              f"in all ~{format_duration(total + extra_s)}", file=stream)
    start = time.monotonic()
    requests = [(p.scenario, p.trials, controllers, trees[p.scenario]) for p, _ in todo]
    try:
        summaries = run_scenario_campaigns(requests, seed, workers, backend, db,
                                           ray_address=ray_address, progress=progress)
    except CampaignInterrupted as exc:  # what each campaign has recorded so far
        _print_summaries(todo, exc.summaries, db, stream)
        raise
    _print_summaries(todo, summaries, db, stream)
    print(f"  campaigns' wall time {format_duration(time.monotonic() - start)} (one worker pool "
          "for all, cheapest campaign first)", file=stream)
    if extras:
        run_extras(db, quick, seed, workers, backend, layers, progress, ray_address, stream)
    report = write_report(db, out)
    print(f"total wall time {format_duration(time.monotonic() - start)}; report {report}",
          file=stream)
    return report


def _print_summaries(todo: Sequence[tuple[CampaignPlan, int]], summaries: Sequence[CampaignSummary],
                     db: Path, stream: TextIO) -> None:
    """Each campaign's summary (recorded / succeeded per controller), in the plan's order."""
    for (item, _), summary in zip(todo, summaries, strict=True):
        print(format_summary(item.scenario, summary, db, wall=False), file=stream)
