"""scripts/reproduce_breakdown.py: the per-phase CPU split of reproduce's trials adds up to
the measured CPU time, names the loop's phases, and leaves the package unpatched."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from anchorwbc import simulation
from anchorwbc.experiments.store import ResultStore
from anchorwbc.scenarios import stand

_SPEC = importlib.util.spec_from_file_location(
    "reproduce_breakdown", Path(__file__).parents[1] / "scripts" / "reproduce_breakdown.py")
breakdown = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(breakdown)


@pytest.fixture(scope="module")
def stand_kind() -> dict:
    return breakdown.measure(1, ["stand"])


def test_phases_add_up_to_the_cpu_time_and_the_loop_dominates(stand_kind):
    kind = stand_kind["stand"]
    assert kind["runs"] == 3 and kind["sampled"] == 3  # 1 trial x 3 controllers
    phases = kind["phases_per_run_s"]
    assert all(v >= 0.0 for v in phases.values())
    assert sum(phases.values()) == pytest.approx(kind["cpu_per_run_s"], rel=1e-9)
    loop = sum(phases[p] for p in ("world steps", "controller steps", "recorder (log rows)",
                                   "fall check", "reference", "world state read"))
    assert phases["world steps"] > 0.0 and phases["controller steps"] > 0.0
    assert loop > 0.5 * kind["cpu_per_run_s"]  # a 4 s stand is mostly its control loop
    assert phases["store write"] > 0.0 and phases["world build (MuJoCo model)"] > 0.0


def test_timers_are_removed_after_the_measurement(stand_kind):
    assert simulation._record.__module__ == "anchorwbc.simulation"
    assert not hasattr(simulation._record, "__wrapped__")
    assert not hasattr(stand.make_world, "__wrapped__")
    assert not hasattr(ResultStore.record_trial, "__wrapped__")


def test_table_scales_by_run_counts(stand_kind):
    text = breakdown.table(stand_kind, (3.0, 2.5), workers=2)
    total = stand_kind["stand"]["cpu_per_run_s"] * 3
    assert f"**{total:.0f}**" in text
    assert "| runs | 3 | 3 |" in text
    assert "x 2 workers x 1 pools = 5 CPU s" in text


def test_clip_unit_is_np_clip_on_floats():
    for x in (-2.0, -1.0, -0.3, -0.0, 0.0, 0.7, 1.0, 1.5, float("inf"), float("-inf")):
        assert simulation._clip_unit(x) == float(np.clip(x, -1.0, 1.0))
    assert np.isnan(simulation._clip_unit(float("nan")))
