"""Robot-independent experiment infrastructure for the Sec. IV Monte-Carlo campaigns.

* :mod:`.store` -- SQLite result store (``campaigns`` and ``trials`` tables).
* :mod:`.runner` -- paired campaign runner (local process pool or Ray), resumable.
* :mod:`.stats` -- Wilson intervals and the exact McNemar test for paired outcomes.
* :mod:`.progress` -- dependency-free progress line.
"""

from .progress import ProgressReporter
from .runner import (
    CampaignInterrupted,
    CampaignMeta,
    CampaignSummary,
    TrialSpec,
    build_specs,
    run_campaign,
    trial_seed,
)
from .stats import mcnemar_exact, outcomes_by_controller, paired_counts, wilson_interval
from .store import CampaignConflictError, ResultStore, campaign_id

__all__ = [
    "CampaignConflictError",
    "CampaignInterrupted",
    "CampaignMeta",
    "CampaignSummary",
    "ProgressReporter",
    "ResultStore",
    "TrialSpec",
    "build_specs",
    "campaign_id",
    "mcnemar_exact",
    "outcomes_by_controller",
    "paired_counts",
    "run_campaign",
    "trial_seed",
    "wilson_interval",
]
