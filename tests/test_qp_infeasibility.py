"""scripts/qp_infeasibility.py: the deletion filter finds an irreducible infeasible set of
a small linear system, keeps the equalities, and drops the rows that are not needed."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np

_SPEC = importlib.util.spec_from_file_location(
    "qp_infeasibility", Path(__file__).parents[1] / "scripts" / "qp_infeasibility.py")
script = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(script)


def _problem(rows: list[tuple[list[float], float, float]]) -> dict:
    G = np.array([r[0] for r in rows], dtype=float)
    limits = np.array([[r[1] for r in rows], [r[2] for r in rows]], dtype=float)
    return {"G": G, "limits": limits, "names": [f"r{i}" for i in range(len(rows))]}


def test_the_deletion_filter_keeps_exactly_the_conflicting_rows():
    """x + y = 1 (equality); x ≥ 2 and y ≥ 0 conflict with it; y ≤ 5, x ≤ 9 and an
    unbounded row are slack.  The IIS is {x ≥ 2, y ≥ 0}; without either it is feasible."""
    inf = np.inf
    p = _problem([([1, 1], 1, 1), ([1, 0], 2, inf), ([0, 1], 0, inf), ([0, 1], -inf, 5),
                  ([1, 0], -inf, 9), ([1, -1], -inf, inf)])
    iis, alone = script.irreducible_set(p)
    assert alone and sorted(iis.tolist()) == [1, 2]
    G, (lo, hi) = p["G"], p["limits"]
    eq = lo == hi
    assert not script.feasible(G, lo, hi, eq, iis)
    for k in iis:
        assert script.feasible(G, lo, hi, eq, np.setdiff1d(iis, [k]))


def test_a_feasible_system_leaves_no_set():
    """DAQP may fail on a feasible system (numerically): the filter then names no rows."""
    p = _problem([([1, 1], 1, 1), ([1, 0], 0, 0.5), ([0, 1], -np.inf, 2)])
    iis, alone = script.irreducible_set(p)
    assert alone and script.feasible(p["G"], *p["limits"], p["limits"][0] == p["limits"][1],
                                     np.array([1, 2]))
    assert iis.size == 0
