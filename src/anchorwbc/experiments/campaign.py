"""Run one of the paper's scenarios as a paired, resumable Monte-Carlo campaign.

:func:`run_scenario_campaign` glues the scenario registry
(:mod:`anchorwbc.experiments.scenarios`) to the generic runner
(:mod:`anchorwbc.experiments.runner`):

* The campaign ``config`` holds everything that changes the physics or the controllers of a
  trial: the scenario's configuration (defaults plus ``--set`` overrides), the package
  version, and the default world / walking / standing / controller settings. The campaign id
  hashes ``(scenario, seed, config)`` only, so re-running the same command finds the campaign
  again and resumes it, whatever the trial count, worker count, backend or controller list.
* The disturbance of trial ``i`` is drawn once from its seed (``trial_seed(seed, i)``) and
  shared by every controller of that trial (paired comparison, as in the paper's Table II).
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

from anchorwbc import __version__
from anchorwbc.experiments.runner import (
    BACKENDS,
    CampaignMeta,
    CampaignSummary,
    TrialSpec,
    build_specs,
    run_campaign,
)
from anchorwbc.experiments.scenarios import SCENARIOS, scenario_config
from anchorwbc.experiments.store import ResultStore
from anchorwbc.experiments.trials import run_trial

__all__ = [
    "DEFAULT_CONTROLLERS",
    "campaign_config",
    "campaign_meta",
    "campaign_specs",
    "format_summary",
    "parse_overrides",
    "physics_defaults",
    "run_scenario_campaign",
    "validate_request",
]

DEFAULT_CONTROLLERS = ("proposed", "standard")


def physics_defaults() -> dict[str, Any]:
    """Default settings that shape every trial but are not scenario options.

    They are part of the campaign identity, so that changing e.g. the world rate, the gait
    or a controller gain starts a new campaign instead of silently mixing results.
    """
    from anchorwbc.controllers import PassiveConfig, ProposedConfig, StandardConfig  # noqa
    from anchorwbc.scenarios.stand import StandConfig  # noqa: PLC0415
    from anchorwbc.scenarios.walk import WalkConfig  # noqa: PLC0415
    from anchorwbc.world import WorldConfig  # noqa: PLC0415

    return {
        "world": asdict(WorldConfig()),
        "walk": asdict(WalkConfig()),
        "stand": asdict(StandConfig()),
        "controllers": {"proposed": asdict(ProposedConfig()),
                        "passive": asdict(PassiveConfig()),
                        "standard": asdict(StandardConfig())},
    }


def campaign_config(scenario: str, overrides: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The campaign configuration (identity-relevant) of ``scenario``.

    Raises:
        ValueError: unknown scenario or unknown override key.
    """
    return {
        "scenario_config": scenario_config(scenario, dict(overrides or {})),
        "package": {"anchorwbc": __version__},
        "defaults": physics_defaults(),
    }


def validate_request(
    scenario: str, trials: int, controllers: Sequence[str], workers: int, backend: str
) -> None:
    """Check a campaign request, raising :class:`ValueError` with a clear message."""
    from anchorwbc.controllers import controller_names  # noqa: PLC0415

    if scenario not in SCENARIOS:
        raise ValueError(f"unknown scenario {scenario!r}; choose one of {sorted(SCENARIOS)}")
    if trials < 1:
        raise ValueError(f"--trials must be >= 1, got {trials}")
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
) -> CampaignMeta:
    """The :class:`CampaignMeta` (with its deterministic id) of a scenario campaign."""
    config = campaign_config(scenario, overrides)
    return CampaignMeta.create(scenario, seed, trials, controllers, config)


def campaign_specs(meta: CampaignMeta) -> list[TrialSpec]:
    """Trial specs of a campaign; each trial's disturbance is drawn once, shared by all
    controllers (``params = {"disturbance": ..., "config": scenario config}``)."""
    scenario = SCENARIOS[meta.scenario]
    cfg = meta.config["scenario_config"]

    def params(trial: int, seed: int) -> dict[str, Any]:
        return {"disturbance": scenario.draw(trial, seed, cfg), "config": cfg}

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
) -> CampaignSummary:
    """Run (or resume) ``trials`` paired trials of ``scenario`` for ``controllers``.

    Args:
        scenario: A name of :data:`~anchorwbc.experiments.scenarios.SCENARIOS`.
        trials: Number of trials (trial indices ``0 .. trials-1``).
        controllers: Registered controller names.
        seed: Campaign seed (trial ``i`` uses ``trial_seed(seed, i)``).
        workers: Worker processes (local) or tasks in flight (Ray).
        backend: ``"local"`` or ``"ray"``.
        db: SQLite result file (created if missing).
        ray_address: Ray cluster address (``None``: local Ray).
        overrides: Scenario options replacing the defaults (part of the campaign identity).
        progress: Show a progress line on stderr.

    Returns:
        The runner's :class:`CampaignSummary`.

    Raises:
        ValueError: Invalid request.
        CampaignInterrupted: Ctrl-C / SIGTERM (recorded trials are kept; re-run to resume).
    """
    controllers = tuple(controllers)
    validate_request(scenario, trials, controllers, workers, backend)
    meta = campaign_meta(scenario, trials, controllers, seed, overrides)
    specs = campaign_specs(meta)
    with ResultStore(db) as store:
        return run_campaign(store, meta, specs, run_trial, workers=workers, backend=backend,
                            ray_address=ray_address, progress=progress)


def parse_overrides(items: Sequence[str] | None) -> dict[str, Any]:
    """``["key=value", ...]`` -> dict; values are parsed as JSON when possible
    (``seconds=3`` -> 3, ``t_range=[1,2]`` -> [1, 2]), else kept as strings."""
    out: dict[str, Any] = {}
    for item in items or ():
        key, sep, raw = item.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"--set expects key=value, got {item!r}")
        try:
            value: Any = json.loads(raw)
        except json.JSONDecodeError:
            value = raw
        out[key.strip()] = value
    return out


def format_summary(scenario: str, summary: CampaignSummary, db: str | Path) -> str:
    """Human-readable multi-line summary of a finished (or interrupted) campaign."""
    lines = [
        f"campaign {summary.campaign_id} ({scenario}) in {db}",
        f"  trials: {summary.total} requested, {summary.skipped} already recorded, "
        f"{summary.ran} run now, {summary.errors} crashed",
    ]
    for name, (succ, recorded) in summary.counts.items():
        lines.append(f"  {name:<10} {succ}/{recorded} succeeded")
    lines.append(f"  wall time {summary.wall_time_s:.1f} s"
                 + (" (interrupted; re-run to resume)" if summary.interrupted else ""))
    return "\n".join(lines)
