"""``reproduce`` end to end on a tiny plan: the paper's campaigns, then the margins and the
ablation, then the report (anchorwbc.experiments.studies.reproduce, reproduce_extras)."""

from __future__ import annotations

import io
from pathlib import Path

import pytest

from anchorwbc.experiments.runner import campaigns as runner_campaigns
from anchorwbc.experiments.store import ResultStore
from anchorwbc.experiments.studies import ablation, reproduce, reproduce_extras
from anchorwbc.experiments.studies.reproduce import CampaignPlan
from anchorwbc.experiments.studies.reproduce_extras import BisectionPlan, SweepPlan


@pytest.fixture
def tiny_plan(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(reproduce, "QUICK_PLAN", (CampaignPlan("stand_push", 1),))
    monkeypatch.setattr(reproduce, "REPRODUCE_CONTROLLERS", ("proposed", "standard"))
    monkeypatch.setattr(reproduce_extras, "SWEEPS", (
        SweepPlan("stand_push", "scenario.force", (0.0,), 1, (0.0, 3500.0), 1),))
    monkeypatch.setattr(reproduce_extras, "BISECTIONS", (
        BisectionPlan("stand_push", "scenario.force", 0.0, 3500.0, 1000.0, 2000.0, ("+y",)),))
    monkeypatch.setattr(reproduce_extras, "BISECTION_CONTROLLERS", ("standard",))
    monkeypatch.setattr(reproduce_extras, "QUICK_ABLATION_TRIALS", {"push": 1})
    monkeypatch.setattr(ablation, "ablation_conditions", lambda: ["ours", "no_armature"])


@pytest.mark.slow
def test_reproduce_runs_margins_and_ablation_and_resumes(tmp_path: Path, tiny_plan) -> None:
    log = io.StringIO()
    report = reproduce.reproduce(tmp_path, workers=1, quick=True, progress=False, stream=log)
    text = report.read_text()
    for section in ("Fig. 4", "Robustness margins", "Largest survived push (bisection)",
                    "Why our Table II differs from the paper's", "| no_armature |"):
        assert section in text
    with ResultStore(tmp_path / "results.sqlite", readonly=True) as store:
        n_rows = len(store.trials())
        assert {s["kind"] for s in store.studies()} == {"sweep", "bisect", "ablation"}
    reproduce.reproduce(tmp_path, workers=1, quick=True, progress=False, stream=io.StringIO())
    with ResultStore(tmp_path / "results.sqlite", readonly=True) as store:
        assert len(store.trials()) == n_rows  # resumed: nothing ran again
    assert "margins and ablation" in log.getvalue()


@pytest.mark.slow
def test_reproduce_runs_all_campaigns_through_one_pool(tmp_path: Path,
                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    """Two campaigns, two workers: one process pool for both (one start-up), each campaign
    recorded in full and summarised."""
    plan = (CampaignPlan("stand", 1), CampaignPlan("stand_push", 1))
    monkeypatch.setattr(reproduce, "QUICK_PLAN", plan)
    monkeypatch.setattr(reproduce, "REPRODUCE_CONTROLLERS", ("proposed", "standard"))
    pools = []

    class CountingPool(runner_campaigns._LocalPool):
        def __init__(self, *args, **kwargs) -> None:
            pools.append(self)
            super().__init__(*args, **kwargs)

    monkeypatch.setattr(runner_campaigns, "_LocalPool", CountingPool)
    log = io.StringIO()
    reproduce.reproduce(tmp_path, workers=2, quick=True, progress=False, stream=log,
                        extras=False)
    assert len(pools) == 1
    with ResultStore(tmp_path / "results.sqlite", readonly=True) as store:
        rows = store.trials()
    assert sorted((r["scenario"], r["controller"]) for r in rows) == [
        ("stand", "proposed"), ("stand", "standard"),
        ("stand_push", "proposed"), ("stand_push", "standard")]
    assert all(r["error"] is None for r in rows)
    text = log.getvalue()
    assert "(stand) in" in text and "(stand_push) in" in text
    assert "one worker pool for all" in text


def test_an_interrupted_reproduce_prints_what_each_campaign_recorded(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Ctrl-C after the first two of four trials (two campaigns through one pool): reproduce
    raises CampaignInterrupted, whose ``summaries`` cover both campaigns, and prints each
    campaign's recorded / succeeded counts before it does; a re-run resumes."""
    from anchorwbc.experiments.runner import CampaignInterrupted
    from anchorwbc.experiments.studies import campaign as campaign_module

    plan = (CampaignPlan("stand", 1), CampaignPlan("stand_push", 1))
    monkeypatch.setattr(reproduce, "QUICK_PLAN", plan)
    monkeypatch.setattr(reproduce, "REPRODUCE_CONTROLLERS", ("proposed", "standard"))
    monkeypatch.setattr(campaign_module, "run_trial",
                        lambda spec: {"success": spec.controller == "proposed"})
    record = runner_campaigns._Recorder.__call__

    def interrupt_after_two(self, row) -> None:
        record(self, row)
        if self.ran == 2:
            raise KeyboardInterrupt

    monkeypatch.setattr(runner_campaigns._Recorder, "__call__", interrupt_after_two)
    log = io.StringIO()
    with pytest.raises(CampaignInterrupted) as info:
        reproduce.reproduce(tmp_path, workers=1, quick=True, progress=False, stream=log,
                            extras=False)
    summaries = info.value.summaries
    assert [s.ran for s in summaries] == [2, 0] and all(s.interrupted for s in summaries)
    assert info.value.summary is summaries[1]  # the first with unrecorded trials
    text = log.getvalue()
    assert "(stand) in" in text and "(stand_push) in" in text
    assert "proposed   1/1 succeeded" in text and "standard   0/1 succeeded" in text
    assert "proposed   0/0 succeeded" in text  # stand_push: nothing recorded yet
    monkeypatch.setattr(runner_campaigns._Recorder, "__call__", record)
    reproduce.reproduce(tmp_path, workers=1, quick=True, progress=False, stream=log,
                        extras=False)
    with ResultStore(tmp_path / "results.sqlite", readonly=True) as store:
        assert len(store.trials()) == 4
