"""The three-controller comparison and the certificate section of the report, on a hand-made
result database (no simulation), checked against values computed here."""

from __future__ import annotations

import math

import pytest

from anchorwbc.experiments.report import write_report
from anchorwbc.experiments.store import ResultStore

# 12 paired push trials
OUTCOMES = {"proposed": [1, 1, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0],
            "passive": [1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 0],
            "standard": [1, 1, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0]}


def _mcnemar(b: int, c: int) -> float:
    n = b + c
    return min(1.0, 2 * sum(math.comb(n, i) for i in range(min(b, c) + 1)) / 2**n)


def _audit(controller: str, trial: int) -> dict:
    if controller == "standard":
        return {}
    passive = controller == "passive"
    return {"p_int_positive_fraction": 0.0 if passive else 0.1 + 0.01 * trial,
            "p_int_max_w": 1e-9 if passive else 20.0 + trial,
            "p_int_positive_integral_j": 0.0 if passive else 2.0,
            "corollary1_worst_violation_j": 1e-4, "corollary1_worst_interval_violation_j": 0.5,
            "theorem1_violations": None, "output_error_over_epsilon_max": 0.2,
            "passivity_relaxed_steps": (3 if trial == 5 else 0) if passive else 0,
            "passivity_slack_max_w": 0.0}


@pytest.fixture(scope="module")
def text(tmp_path_factory: pytest.TempPathFactory) -> str:
    db = tmp_path_factory.mktemp("db") / "results.sqlite"
    with ResultStore(db) as store:
        store.register_campaign("push0000", "push", 1, 12, list(OUTCOMES),
                                {"scenario_config": {"seconds": 5.0}})
        for name, outcomes in OUTCOMES.items():
            for trial, ok in enumerate(outcomes):
                store.record_trial({"campaign_id": "push0000", "scenario": "push",
                                    "controller": name, "trial": trial, "seed": trial,
                                    "success": ok, "failure_reason": None if ok else "torso tilt",
                                    **_audit(name, trial)})
    return write_report(db, db.parent / "out").read_text(encoding="utf-8")


def _row(text: str, *first: str) -> list[str]:
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if tuple(cells[: len(first)]) == first:
            return cells
    raise AssertionError(f"no row {first}")


def test_three_controller_successes(text: str) -> None:
    rows = [[c.strip() for c in line.strip().strip("|").split("|")]
            for line in text.splitlines() if line.startswith("| push | 8/12")]
    assert len(rows) == 1
    assert rows[0][2].startswith("11/12 [") and rows[0][3].startswith("3/12 [")


def test_mcnemar_passive_vs_proposed_and_standard(text: str) -> None:
    prop = _row(text, "push", "passive vs proposed")
    assert prop[2:7] == ["12", "3", "0", "8", "1"]
    assert float(prop[7]) == pytest.approx(_mcnemar(3, 0), rel=1e-2)
    std = _row(text, "push", "passive vs standard")
    assert std[2:7] == ["12", "8", "0", "3", "1"]
    assert float(std[7]) == pytest.approx(_mcnemar(8, 0), rel=1e-2)


def test_certificate_section(text: str) -> None:
    assert "## Certificate audit" in text
    proposed = _row(text, "push", "proposed", "12")
    assert proposed[3] == f"{(0.1 + 0.01 * 5.5):.4f} / {0.21:.4f}"  # median / max
    assert proposed[4] == "25.5 / 31"
    passive = _row(text, "push", "passive", "12")
    assert passive[3] == "0.0000 / 0.0000"
    assert passive[8] == "n/a"  # Theorem 1 not claimed under pushes
    assert passive[10] == "3 (1)"
    standard = _row(text, "push", "standard", "12")
    assert set(standard[3:]) == {"—"}
