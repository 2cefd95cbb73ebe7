"""What a campaign run returns (:class:`~anchorwbc.experiments.runner.outcome.CampaignSummary`) or
raises on Ctrl-C / SIGTERM (:class:`~anchorwbc.experiments.runner.outcome.CampaignInterrupted`,
carrying the summary of what was recorded)."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any


@dataclass
class CampaignSummary:
    """Outcome of :func:`~.campaigns.run_campaign` (counts cover the requested specs only)."""

    campaign_id: str
    total: int
    skipped: int
    ran: int
    errors: int
    interrupted: bool
    wall_time_s: float
    counts: dict[str, tuple[int, int]]

    def as_dict(self) -> dict[str, Any]:
        """Plain-dict view (JSON-friendly)."""
        return asdict(self)


class CampaignInterrupted(KeyboardInterrupt):
    """Raised by :func:`~.campaigns.run_campaign` (and ``run_campaigns``) on Ctrl-C / SIGTERM;
    ``summary`` has what was recorded of the first campaign with unrecorded trials,
    ``summaries`` that of every campaign of the call, in order."""

    def __init__(self, summary: CampaignSummary,
                 summaries: list[CampaignSummary] | None = None) -> None:
        super().__init__(f"campaign {summary.campaign_id} interrupted")
        self.summary = summary
        self.summaries = list(summaries) if summaries is not None else [summary]
