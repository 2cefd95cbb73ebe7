"""The examples run: a tree built in Python, a third-party controller package found through
its entry point (stands, walks, runs in a campaign, shows in ``config show``), and a new
campaign scenario."""

from __future__ import annotations

import json
import os
import sqlite3
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).parents[2] / "examples"


def _run(args: list[str], env: dict | None = None, timeout: float = 300):
    proc = subprocess.run(args, capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, **(env or {})})
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc


def test_custom_gains_builds_a_tree_and_walks():
    proc = _run([sys.executable, str(EXAMPLES / "custom_gains.py"), "--seconds", "1.5"])
    summary = json.loads(proc.stdout[:proc.stdout.rindex("}") + 1])
    assert summary["fell"] is False
    assert "kp in the recorded tree: 400.0" in proc.stdout


@pytest.fixture(scope="module")
def installed_controller(tmp_path_factory) -> dict:
    """The example package as the interpreter sees an installed one: its code on the path
    and a distribution's metadata with the entry point (what ``pip install`` writes)."""
    site = tmp_path_factory.mktemp("site")
    info = site / "anchorwbc_my_controller-0.1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: anchorwbc-my-controller\n"
                                   "Version: 0.1.0\n")
    with open(EXAMPLES / "my_controller" / "pyproject.toml", "rb") as fh:
        points = tomllib.load(fh)["project"]["entry-points"]["anchorwbc.controllers"]
    (info / "entry_points.txt").write_text(
        "[anchorwbc.controllers]\n" + "".join(f"{k} = {v}\n" for k, v in points.items()))
    paths = [str(site), str(EXAMPLES / "my_controller" / "src"), os.environ.get("PYTHONPATH")]
    return {"PYTHONPATH": os.pathsep.join(p for p in paths if p)}


def _cli(*argv: str) -> list[str]:
    return [sys.executable, "-m", "anchorwbc.cli", *argv]


def test_third_party_controller_stands_and_walks(installed_controller, tmp_path):
    _run(_cli("stand", "--controller", "smoothed_standard", "--out", str(tmp_path / "s"),
              "--no-progress"), installed_controller)
    stand = json.loads((tmp_path / "s" / "summary.json").read_text())
    assert not stand["fell"] and stand["final_com_error_m"] < 0.01
    assert stand["filter_energy_change"] != 0.0  # its own summary reached the output
    _run(_cli("walk", "--controller", "smoothed_standard", "--out", str(tmp_path / "w"),
              "--no-progress"), installed_controller)
    walk = json.loads((tmp_path / "w" / "summary.json").read_text())
    assert not walk["fell"] and walk["steps_completed"] == walk["steps_planned"]
    assert walk["config"]["controllers"]["smoothed_standard"]["smoothing_s"] == 0.002


def test_third_party_controller_in_config_show_and_a_campaign(installed_controller,
                                                              tmp_path):
    import yaml

    proc = _run(_cli("config", "show", "walk", "--controller", "smoothed_standard", "--set",
                     "controllers.smoothed_standard.smoothing_s=0.004"), installed_controller)
    assert yaml.safe_load(proc.stdout)["controllers"]["smoothed_standard"]["smoothing_s"] == 0.004
    db = tmp_path / "c.sqlite"
    _run(_cli("campaign", "push", "--trials", "1", "--controllers", "smoothed_standard,standard",
              "--db", str(db), "--no-progress", "--set", "seconds=1.5"), installed_controller)
    with sqlite3.connect(db) as con:
        rows = con.execute("SELECT controller, success FROM trials ORDER BY controller").fetchall()
    assert rows == [("smoothed_standard", 1), ("standard", 1)]


def test_my_scenario_runs_a_seeded_campaign(tmp_path):
    db = tmp_path / "shove.sqlite"
    args = [sys.executable, str(EXAMPLES / "my_scenario.py"), "--trials", "2", "--seconds", "1.5",
            "--db", str(db)]
    _run(args)
    with sqlite3.connect(db) as con:
        rows = con.execute("SELECT controller, trial, disturbance_json FROM trials "
                           "ORDER BY trial, controller").fetchall()
    assert len(rows) == 4
    # paired: both controllers of a trial got the same drawn shove
    assert rows[0][2] == rows[1][2] and rows[2][2] == rows[3][2] and rows[0][2] != rows[2][2]
    assert "0 run now" in _run(args).stdout  # resumed: nothing left to run
