"""Run one of the paper's scenarios as a paired, resumable Monte-Carlo campaign.

:func:`run_scenario_campaign` glues the scenario registry
(:mod:`anchorwbc.experiments.scenarios`) to the generic runner
(:mod:`anchorwbc.experiments.runner`):

* The campaign ``config`` is the resolved configuration tree (:mod:`anchorwbc.config`:
  robot, world, gait, estimator, the scenario's options, and each run controller's own
  section) plus the package version.  The campaign id hashes ``(scenario, seed, config)``
  only, so re-running the same command finds the campaign again and resumes it, whatever
  the trial count, worker count or backend; changing any option of the tree (e.g.
  ``--set controllers.standard.kp=400``) or the set of controllers starts a new campaign.
* The disturbance of trial ``i`` is drawn once from its seed (``trial_seed(seed, i)``) and
  shared by every controller of that trial (paired comparison, as in the paper's Table II).
  Each controller's trial runs the tree with only its own ``controllers.<name>`` section.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from anchorwbc import __version__
from anchorwbc.config import Layer, RunConfig, resolve_command, tree_from_dict
from anchorwbc.controllers import controller_names
from anchorwbc.experiments.runner import (
    BACKENDS,
    CampaignMeta,
    CampaignSummary,
    TrialSpec,
    build_specs,
    run_campaign,
    run_campaigns,
)
from anchorwbc.experiments.scenarios import draw, get_scenario
from anchorwbc.experiments.store import ResultStore
from anchorwbc.experiments.trials import run_trial

__all__ = [
    "DEFAULT_CONTROLLERS",
    "campaign_config",
    "campaign_meta",
    "campaign_specs",
    "campaign_tree",
    "format_summary",
    "run_scenario_campaign",
    "run_scenario_campaigns",
    "validate_request",
]

DEFAULT_CONTROLLERS = ("proposed", "standard")
#: The largest ``--trials`` of one campaign (1000 x the paper's 100; every trial's draw and
#: spec is built before the first one runs).
MAX_TRIALS = 100_000


def campaign_tree(scenario: str, controllers: Sequence[str] = DEFAULT_CONTROLLERS,
                  layers: Sequence[Layer] = (),
                  overrides: Mapping[str, Any] | None = None) -> RunConfig:
    """The resolved tree of a campaign of ``scenario`` running ``controllers``.

    ``overrides`` (scenario options, as ``--set KEY=VALUE`` without the ``scenario.``
    prefix) is applied after ``layers``.

    Raises:
        ~anchorwbc.config.run_config.ConfigError: unknown scenario, invalid option (one-line
            message).
    """
    layers = list(layers)
    if overrides:
        layers.append(Layer("overrides", {"scenario": dict(overrides)}))
    return resolve_command("campaign", list(controllers), layers, scenario=scenario)


def campaign_config(tree: RunConfig) -> dict[str, Any]:
    """The campaign configuration (identity-relevant): the tree and the package version."""
    return {"tree": tree.to_dict(), "package": {"anchorwbc": __version__}}


def validate_request(
    scenario: str, trials: int, controllers: Sequence[str], workers: int, backend: str
) -> None:
    """Check a campaign request, raising :class:`ValueError` with a clear message."""
    get_scenario(scenario)  # ConfigError (a ValueError) for an unknown one
    if trials < 1:
        raise ValueError(f"--trials must be >= 1, got {trials}")
    if trials > MAX_TRIALS:
        raise ValueError(f"--trials {trials}: at most {MAX_TRIALS} trials per campaign; "
                         "run it in parts (campaigns resume: a larger --trials extends one)")
    if workers < 1:
        raise ValueError(f"--workers must be >= 1, got {workers}")
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; choose one of {list(BACKENDS)}")
    if not controllers:
        raise ValueError("no controllers given")
    known = controller_names()
    unknown = [name for name in controllers if name not in known]
    if unknown:
        raise ValueError(f"unknown controller(s) {unknown}; registered: {known}")
    if len(set(controllers)) != len(controllers):
        raise ValueError(f"duplicate controllers in {list(controllers)}")


def campaign_meta(
    scenario: str,
    trials: int,
    controllers: Sequence[str],
    seed: int,
    overrides: Mapping[str, Any] | None = None,
    tree: RunConfig | None = None,
) -> CampaignMeta:
    """The :class:`~anchorwbc.experiments.runner.specs.CampaignMeta` (with its deterministic id) of
    a scenario campaign of the tree ``tree`` (default: :func:`campaign_tree` of ``controllers`` and
    ``overrides``)."""
    if tree is None:
        tree = campaign_tree(scenario, controllers, overrides=overrides)
    return CampaignMeta.create(scenario, seed, trials, controllers, campaign_config(tree))


def campaign_specs(meta: CampaignMeta, tree: RunConfig | None = None) -> list[TrialSpec]:
    """Trial specs of a campaign; each trial's disturbance is drawn once, shared by all
    controllers (``params = {"disturbance": ..., "config": the tree as a dict}``)."""
    data = meta.config["tree"]
    if tree is None:
        tree = tree_from_dict("campaign", data, scenario=meta.scenario)

    def params(trial: int, seed: int) -> dict[str, Any]:
        return {"disturbance": draw(meta.scenario, trial, seed, tree), "config": data}

    return build_specs(meta, params)


def run_scenario_campaign(
    scenario: str,
    trials: int,
    controllers: Sequence[str] = DEFAULT_CONTROLLERS,
    seed: int = 0,
    workers: int = 1,
    backend: str = "local",
    db: str | Path = "results.sqlite",
    ray_address: str | None = None,
    overrides: Mapping[str, Any] | None = None,
    progress: bool = True,
    layers: Sequence[Layer] = (),
    tree: RunConfig | None = None,
    retry_errors: bool = True,
) -> CampaignSummary:
    """Run (or resume) ``trials`` paired trials of ``scenario`` for ``controllers``.

    Args:
        scenario: A registered scenario (:func:`~anchorwbc.experiments.scenarios.scenario_names`).
        trials: Number of trials (trial indices ``0 .. trials-1``).
        controllers: Registered controller names.
        seed: Campaign seed (trial ``i`` uses ``trial_seed(seed, i)``).
        workers: Worker processes (local) or tasks in flight (Ray).
        backend: ``"local"`` or ``"ray"``.
        db: SQLite result file (created if missing).
        ray_address: Ray cluster address (``None``: local Ray).
        overrides: Scenario options replacing the defaults (part of the campaign identity).
        progress: Show a progress line on stderr.
        layers: Configuration layers (``--config``, ``--set``) of the campaign's tree.
        tree: An already resolved tree (then ``layers`` and ``overrides`` are ignored).
        retry_errors: Re-run trials recorded as crashed (False: keep them).

    Returns:
        The runner's :class:`~anchorwbc.experiments.runner.outcome.CampaignSummary`.

    Raises:
        ValueError: Invalid request (:class:`~anchorwbc.config.ConfigError` for the tree).
        ~anchorwbc.experiments.runner.outcome.CampaignInterrupted: Ctrl-C / SIGTERM (recorded trials
            are kept; re-run to resume).
    """
    controllers = tuple(controllers)
    validate_request(scenario, trials, controllers, workers, backend)
    if tree is None:
        tree = campaign_tree(scenario, controllers, layers, overrides)
    meta = campaign_meta(scenario, trials, controllers, seed, tree=tree)
    specs = campaign_specs(meta, tree)
    with ResultStore(db) as store:
        return run_campaign(store, meta, specs, run_trial, workers=workers, backend=backend,
                            ray_address=ray_address, progress=progress,
                            retry_errors=retry_errors)


def run_scenario_campaigns(
    requests: Sequence[tuple[str, int, Sequence[str], RunConfig]],
    seed: int = 0,
    workers: int = 1,
    backend: str = "local",
    db: str | Path = "results.sqlite",
    ray_address: str | None = None,
    progress: bool = True,
    retry_errors: bool = True,
) -> list[CampaignSummary]:
    """Run (or resume) several campaigns ``(scenario, trials, controllers, resolved tree)``
    through one worker pool (one start-up for all); one summary per request, in order.

    Raises:
        ValueError: an invalid request.
        ~anchorwbc.experiments.runner.outcome.CampaignInterrupted: Ctrl-C / SIGTERM (recorded trials
            are kept; re-run to resume).
    """
    items = []
    for scenario, trials, controllers, tree in requests:
        controllers = tuple(controllers)
        validate_request(scenario, trials, controllers, workers, backend)
        meta = campaign_meta(scenario, trials, controllers, seed, tree=tree)
        items.append((meta, campaign_specs(meta, tree)))
    with ResultStore(db) as store:
        return run_campaigns(store, items, run_trial, workers=workers, backend=backend,
                             ray_address=ray_address, progress=progress,
                             retry_errors=retry_errors)


def format_summary(scenario: str, summary: CampaignSummary, db: str | Path,
                   wall: bool = True) -> str:
    """Human-readable multi-line summary of a finished (or interrupted) campaign (``wall``:
    with its wall time; off for campaigns that shared a pool, whose time is the pool's)."""
    lines = [
        f"campaign {summary.campaign_id} ({scenario}) in {db}",
        f"  {summary.total // max(len(summary.counts), 1)} trials x {len(summary.counts)} "
        f"controllers = {summary.total} runs requested: {summary.skipped} already recorded, "
        f"{summary.ran} run now, {summary.errors} crashed",
    ]
    for name, (succ, recorded) in summary.counts.items():
        lines.append(f"  {name:<10} {succ}/{recorded} succeeded")
    if wall:
        lines.append(f"  wall time {summary.wall_time_s:.1f} s"
                     + (" (interrupted; re-run to resume)" if summary.interrupted else ""))
    return "\n".join(lines)
