"""The trial function the campaign runner calls in its workers: one seeded run."""

from __future__ import annotations

from typing import Any

from anchorwbc.experiments.runner import TrialSpec
from anchorwbc.experiments.scenarios import SCENARIOS


def run_trial(spec: TrialSpec) -> dict[str, Any]:
    """Run ``spec.controller`` on ``spec.scenario`` with the drawn disturbance in
    ``spec.params["disturbance"]`` and the scenario configuration ``spec.params["config"]``."""
    scenario = SCENARIOS[spec.scenario]
    dist = spec.params["disturbance"]
    metrics = scenario.run(spec.controller, dist, spec.params["config"])
    metrics["disturbance"] = dist
    return metrics
