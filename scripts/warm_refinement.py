"""The warm start's refinement step on a clean walk: how often it answers, and how close.

Runs the bench's closed-loop walk (1 kHz, true state) of one controller and records every
refinement step (:func:`anchorwbc.qp.range_space.refine`, taken for a candidate with the
right working set that failed only on accuracy).  For each it solves the same QP cold with
DAQP and prints, over all of them: the stationarity residual ‖Hx + g + A_Wᵀν‖∞ over its tolerance
1e-9 (1 + ‖g + A_Wᵀν‖∞) before and after the one refinement step, and
‖x − x_DAQP‖∞ / (1 + ‖x_DAQP‖∞) of the unrefined and the refined candidate; then the
solver's counters (warm hits, corrected, cold, refined).

Run: ``python scripts/warm_refinement.py [standard|proposed|passive] [SECONDS]`` (default
standard, 6 s; about 30 s).
"""

from __future__ import annotations

import sys

import numpy as np

from anchorwbc.bench import bench_tree, run_controller
from anchorwbc.qp import active_set
from anchorwbc.qp.range_space import stationarity
from anchorwbc.qp.solver import DaqpSolver, QPProblem


def _copy(p: QPProblem) -> QPProblem:
    h = None if p.H is None else p.H.copy()
    rows = None if p.h_rows is None else p.h_rows.copy()
    diag = None if p.h_diag is None else p.h_diag.copy()
    return QPProblem(h, p.g.copy(), p.lb.copy(), p.ub.copy(), p.C.copy(), p.cl.copy(),
                     p.cu.copy(), p.equality.copy(), diag, rows)


def record(name: str, seconds: float) -> tuple[list[tuple], dict[str, int]]:
    """(problem, unrefined x, its stationarity ratio, refined x, its ratio) per refinement
    step taken (accepted or not), and the solver's counters."""
    seen: list[tuple] = []
    original = active_set.refine
    tol = active_set.ActiveSetWarmStart(DaqpSolver()).stationarity_rtol

    def ratio(p: QPProblem, x: np.ndarray, y: np.ndarray) -> float:
        return float(np.abs(stationarity(p, x, y)).max() / (tol * (1.0 + np.abs(y).max())))

    def recording(p, hinv, a, b, chol, x, y, nu):
        out = original(p, hinv, a, b, chol, x, y, nu)
        if out is not None:
            seen.append((_copy(p), x.copy(), ratio(p, x, y), out[0].copy(),
                         ratio(p, out[0], out[2])))
        return out

    active_set.refine = recording
    try:
        run = run_controller(name, bench_tree((name,), seconds=seconds, warmup=0.5))
    finally:
        active_set.refine = original
    return seen, run.warm_start


def main(argv: list[str]) -> None:
    name = argv[0] if argv else "standard"
    seconds = float(argv[1]) if len(argv) > 1 else 6.0
    seen, counts = record(name, seconds)
    print(f"{name}, {seconds:g} s clean walk at 1 kHz: {counts}")
    if not seen:
        print("no candidate needed refinement")
        return
    cold = DaqpSolver()
    dev_before, dev_after = [], []
    for p, x, _, refined, _ in seen:
        ref = cold.solve(p).x
        scale = 1.0 + np.abs(ref).max()
        dev_before.append(np.abs(x - ref).max() / scale)
        dev_after.append(np.abs(refined - ref).max() / scale)
    before = [r[2] for r in seen]
    after = [r[4] for r in seen]
    print(f"{len(seen)} refinement steps, {counts.get('refined', 0)} accepted")
    print(f"stationarity / tolerance: before median {np.median(before):.3g} max "
          f"{np.max(before):.3g}; after median {np.median(after):.3g} max {np.max(after):.3g}")
    print(f"|x - x_DAQP| / (1 + |x_DAQP|): unrefined median {np.median(dev_before):.2e} "
          f"max {np.max(dev_before):.2e}; refined median {np.median(dev_after):.2e} "
          f"max {np.max(dev_after):.2e}")

if __name__ == "__main__":
    main(sys.argv[1:])
