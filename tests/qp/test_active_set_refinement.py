"""The warm start's refinement step (anchorwbc.qp.active_set, "Refinement"): one step of
iterative refinement of the working set's KKT system, then the same verification."""

from __future__ import annotations

import numpy as np
import pytest

from anchorwbc.bench import bench_tree, run_controller
from anchorwbc.qp import active_set
from anchorwbc.qp.active_set import ActiveSetWarmStart
from anchorwbc.qp.range_space import InverseHessian
from anchorwbc.qp.solver import DaqpSolver, QPProblem
from anchorwbc.qp.working_set import WorkingSet


def _equality_problem(rng: np.random.Generator, structured: bool, n: int = 14, m: int = 5,
                      r: int = 4) -> QPProblem:
    """A strictly convex QP with m equality rows and nothing else (its optimum is the KKT
    system's solution, and every row is in the working set)."""
    p = QPProblem.allocate(n, np.ones(m, bool), num_cost_rows=r if structured else None)
    rows = rng.standard_normal((r, n))
    if structured:
        p.h_diag[:] = rng.uniform(0.5, 2.0, n)
        p.h_rows = rows
    else:
        p.H[:] = rows.T @ rows + np.eye(n)
    p.g[:] = rng.standard_normal(n)
    p.C[:] = rng.standard_normal((m, n))
    p.cl[:] = p.cu[:] = rng.standard_normal(m)
    return p


def _kkt_solution(p: QPProblem) -> tuple[np.ndarray, np.ndarray]:
    """(x, ν) of [H Aᵀ; A 0] [x; ν] = [−g; b], solved densely."""
    n, m = p.n, p.C.shape[0]
    k = np.zeros((n + m, n + m))
    k[:n, :n], k[:n, n:], k[n:, :n] = p.hessian(), p.C.T, p.C
    sol = np.linalg.solve(k, np.concatenate([-p.g, p.cu]))
    return sol[:n], sol[n:]


@pytest.mark.parametrize("structured", [True, False])
def test_one_refinement_step_recovers_the_kkt_solution(structured):
    """From a candidate off by 1e-5 (relative), one step lands on the KKT solution to 1e-10
    and passes the full verification; the unrefined candidate does not."""
    rng = np.random.default_rng(11)
    p = _equality_problem(rng, structured)
    x_star, nu_star = _kkt_solution(p)
    n, m = p.n, p.C.shape[0]
    solver = ActiveSetWarmStart(DaqpSolver())
    ws = WorkingSet(n + np.arange(m), np.zeros(0, np.intp), np.zeros(0), n + m)
    hinv = InverseHessian(p)
    a, b = p.C.copy(), p.cu.copy()
    s, _ = hinv.quad(a, p.g)
    chol = np.linalg.cholesky(s)
    x = x_star * (1.0 + 1e-5 * rng.standard_normal(n))
    nu = nu_star * (1.0 + 1e-5 * rng.standard_normal(m))
    y = p.g + a.T @ nu
    stack, limits = p.stacked()
    assert solver._verify(p, stack, limits, x, y, b, nu, ws) is not None
    refined = solver._refine(p, hinv, a, b, chol, x, y, nu, ws)
    assert refined is not None
    assert np.max(np.abs(refined - x_star)) <= 1e-10 * (1.0 + np.max(np.abs(x_star)))


def test_refined_solves_match_cold_solves_on_the_standard_walk(monkeypatch):
    """On the standard controller's clean walk the candidates that fail only on accuracy
    are refined instead of solved cold, and every refined answer equals DAQP's cold
    answer on the same QP to 1e-9 (relative to 1 + ‖x‖∞)."""
    seen: list[tuple[QPProblem, np.ndarray]] = []
    refine = ActiveSetWarmStart._refine

    def recording(self, p, *args):
        x = refine(self, p, *args)
        if x is not None:
            copy = QPProblem(None, p.g.copy(), p.lb.copy(), p.ub.copy(), p.C.copy(),
                             p.cl.copy(), p.cu.copy(), p.equality.copy(), p.h_diag.copy(),
                             p.h_rows.copy())
            seen.append((copy, x.copy()))
        return x

    monkeypatch.setattr(active_set.ActiveSetWarmStart, "_refine", recording)
    run = run_controller("standard", bench_tree(("standard",), seconds=1.5, warmup=0.2))
    assert not run.fell and run.qp_failures == 0
    assert run.warm_start["refined"] == len(seen) >= 5
    cold = DaqpSolver()
    for p, x in seen:
        ref = cold.solve(p)
        assert ref.ok
        assert np.max(np.abs(x - ref.x)) <= 1e-9 * (1.0 + np.max(np.abs(ref.x)))
