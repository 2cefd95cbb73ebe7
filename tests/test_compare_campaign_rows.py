"""The no-move check's script, scripts/compare_campaign_rows.py: two stores' trial rows
equal field by field, timings aside."""

from __future__ import annotations

import importlib.util
import json
import sqlite3
from pathlib import Path

_SPEC = importlib.util.spec_from_file_location(
    "compare_campaign_rows", Path(__file__).parents[1] / "scripts" / "compare_campaign_rows.py")
rows = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(rows)


def _store(path: Path, energy: dict[int, float], wall: float = 1.0,
           extra: dict | None = None) -> str:
    conn = sqlite3.connect(path)
    conn.execute("CREATE TABLE trials (id INTEGER PRIMARY KEY, campaign_id TEXT, controller "
                 "TEXT, trial INTEGER, success INTEGER, energy_tau2 REAL, wall_time_s REAL, "
                 "extra_json TEXT)")
    for trial, e in energy.items():
        conn.execute("INSERT INTO trials (campaign_id, controller, trial, success, energy_tau2,"
                     " wall_time_s, extra_json) VALUES ('c', 'proposed', ?, 1, ?, ?, ?)",
                     (trial, e, wall + trial, json.dumps(extra or {"qp_failures": 0})))
    conn.commit()
    conn.close()
    return str(path)


def test_identical_rows_pass_whatever_the_timings(tmp_path, capsys):
    a = _store(tmp_path / "a.sqlite", {0: 1.5, 1: 2.5})
    b = _store(tmp_path / "b.sqlite", {0: 1.5, 1: 2.5}, wall=9.0,
               extra={"qp_failures": 0, "solve_time_us": 3.0})
    assert rows.main([a, b]) == 0
    assert "2 paired rows, 0 differing" in capsys.readouterr().out


def test_a_last_bit_a_field_of_extra_or_a_missing_row_fails(tmp_path, capsys):
    a = _store(tmp_path / "a.sqlite", {0: 1.5, 1: 2.5, 2: 1.0})
    b = _store(tmp_path / "b.sqlite", {0: 1.5, 1: 2.5 * (1 + 2e-16)},
               extra={"qp_failures": 1})
    assert rows.main([a, b]) == 1
    out = capsys.readouterr().out
    assert "energy_tau2" in out and "extra_json.qp_failures" in out
    assert "only in before: proposed trial 2" in out
    assert rows.main([a, b, "--rtol", "1e-15"]) == 1  # qp_failures still differs
    assert rows.main([str(tmp_path / "none.sqlite"), b]) == 2
