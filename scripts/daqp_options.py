"""DAQP 0.11's own levers on the cold solve: equality reduction and a reused workspace.

Records the QPs that reach DAQP in 1 s of the bench's walk under Table I level-3 noise
(as ``scripts/daqp_cold_path.py`` does), takes each in the form
:class:`anchorwbc.qp.solver.DaqpSolver` passes (finite rows only), and solves it again,
interleaved, six ways: ``daqp.solve`` as the solver calls it (no ``eq_reduction`` given:
DAQP's default, 0 = automatic), with ``eq_reduction`` −1 (off), 0 and 1 (forced), and a
``daqp.Model`` per row structure (``setup`` once, then ``update`` of H, f, A and the
limits and ``solve``) with the reduction off and forced.  Prints per way the median and
p99 wall time [µs], the largest ‖x − x_first‖∞ / (1 + ‖x_first‖∞) against the first way,
and the number of failed solves.  Timings are only comparable within one run.

Run: ``python scripts/daqp_options.py [standard|proposed]`` (about 1 min).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from pathlib import Path

import daqp
import numpy as np

from anchorwbc.qp.solver import DAQP_INF, finite_rows

sys.path.insert(0, str(Path(__file__).parent))
from daqp_cold_path import record  # noqa: E402 - the sibling script's recorder

SETTINGS = {"primal_tol": 1e-7, "iter_limit": 2000}


def daqp_form(r: dict) -> tuple:
    """(H, f, A, bu, bl, sense) as DaqpSolver gives them to DAQP."""
    rows = finite_rows(r["limits"])
    sense = np.zeros(r["G"].shape[0], np.int32)
    sense[r["n"]:][r["eq"]] = 5
    bl, bu = r["limits"].take(rows, axis=1)
    return (r["H"], r["g"], np.ascontiguousarray(r["G"][rows]), np.minimum(bu, DAQP_INF),
            np.maximum(bl, -DAQP_INF), sense[rows].copy())


def one_shot(eq_reduction: int | None) -> Callable[[tuple], tuple]:
    extra = {} if eq_reduction is None else {"eq_reduction": eq_reduction}

    def run(p: tuple) -> tuple:
        t0 = time.perf_counter()
        x, _, flag, _ = daqp.solve(*p, **SETTINGS, **extra)
        return time.perf_counter() - t0, x, flag
    return run


def reused(eq_reduction: int) -> Callable[[tuple], tuple]:
    models: dict[tuple, daqp.Model] = {}

    def run(p: tuple) -> tuple:
        key = (p[2].shape, p[5].tobytes())
        t0 = time.perf_counter()
        model = models.get(key)
        if model is None:
            model = models[key] = daqp.Model()
            model.settings = {**SETTINGS, "eq_reduction": eq_reduction}
            model.setup(*p)
        else:
            model.update(H=p[0], f=p[1], A=p[2], bupper=p[3], blower=p[4])
        x, _, flag, _ = model.solve()
        return time.perf_counter() - t0, x, flag
    return run


def main(argv: list[str]) -> None:
    name = argv[0] if argv else "standard"
    problems = [daqp_form(r) for r in record(name, 3)]
    ways = {"as the solver calls it": one_shot(None), "eq_reduction -1 (off)": one_shot(-1),
            "eq_reduction 0 (auto)": one_shot(0), "eq_reduction 1 (on)": one_shot(1),
            "Model, reduction off": reused(-1), "Model, reduction on": reused(1)}
    times = {k: [] for k in ways}
    dev = dict.fromkeys(ways, 0.0)
    fails = dict.fromkeys(ways, 0)
    for _ in range(3):
        for p in problems:
            first = None
            for key, way in ways.items():
                dt, x, flag = way(p)
                first = x if first is None else first
                times[key].append(dt * 1e6)
                fails[key] += flag not in (1, 2)
                dev[key] = max(dev[key], float(np.abs(x - first).max()
                                               / (1.0 + np.abs(first).max())))
    print(f"{name}: {len(problems)} QPs from the level-3 noisy walk, each solved 3 times")
    for key in ways:
        print(f"  {key:24s} median {np.median(times[key]):6.1f} µs  p99 "
              f"{np.percentile(times[key], 99):7.1f}  max dev {dev[key]:.1e}  fails {fails[key]}")


if __name__ == "__main__":
    main(sys.argv[1:])
