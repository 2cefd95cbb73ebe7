"""The verified active-set warm start (anchorwbc.qp.active_set) against cold DAQP solves."""

from __future__ import annotations

import numpy as np
import pytest

from anchorwbc.qp.active_set import ActiveSetWarmStart
from anchorwbc.qp.probing import probe_due
from anchorwbc.qp.solver import DaqpSolver, QPProblem


def _random_problem(rng: np.random.Generator, n: int = 12, m_eq: int = 3, m_in: int = 10,
                    r: int = 4, structured: bool = True) -> QPProblem:
    """A strictly convex QP with equality rows, inequality rows, and bounds, some active."""
    equality = np.r_[np.ones(m_eq, bool), np.zeros(m_in, bool)]
    p = QPProblem.allocate(n, equality, num_cost_rows=r if structured else None)
    _refill(p, rng, m_eq)
    return p


def _refill(p: QPProblem, rng: np.random.Generator, m_eq: int, scale: float = 1.0) -> None:
    n, m = p.n, p.C.shape[0]
    rows = rng.standard_normal((p.h_rows.shape[0] if p.structured else n, n))
    if p.structured:
        p.h_diag[:] = rng.uniform(0.5, 2.0, n)
        p.h_rows = rows
    else:
        p.H[:] = rows.T @ rows + np.eye(n)
    p.g[:] = scale * rng.standard_normal(n)
    p.C[:] = rng.standard_normal((m, n))
    x0 = rng.standard_normal(n)
    c0 = p.C @ x0
    p.cl[:m_eq] = p.cu[:m_eq] = c0[:m_eq]
    p.cl[m_eq:] = -np.inf
    p.cu[m_eq:] = c0[m_eq:] + 0.1  # x0 is strictly feasible: the QP is feasible
    p.lb[:] = x0 - 0.5
    p.ub[:] = np.inf


@pytest.mark.parametrize("structured", [True, False])
def test_warm_solves_equal_cold_solves(structured):
    rng = np.random.default_rng(3)
    warm, cold = ActiveSetWarmStart(DaqpSolver()), DaqpSolver()
    p = _random_problem(rng, structured=structured)
    base = {k: getattr(p, k).copy() for k in ("g", "C", "cu", "lb")}
    active = []
    for k in range(40):
        if k:  # a nearby problem: same structure, perturbed data (like the next step's QP)
            for key, value in base.items():
                noise = rng.standard_normal(value.shape)
                getattr(p, key)[:] = value + 0.02 * np.where(np.isfinite(value), noise, 0.0)
            p.cl[:3] = p.cu[:3]
        a, b = warm.solve(p), cold.solve(p)
        assert a.ok and b.ok
        assert np.linalg.norm(a.x - b.x) <= 1e-6 * (1.0 + np.linalg.norm(b.x))
        z = np.concatenate([p.lb - b.x, p.C[3:] @ b.x - p.cu[3:]])
        active.append(int(np.sum(z > -1e-7)))
    assert min(active) > 0  # inequalities were active, so the sets were exercised
    assert warm.warm_hits + warm.corrected > 20  # and the warm path answered most solves
    assert warm.warm_hits + warm.corrected + warm.cold_solves == 40


def test_repeated_problem_is_solved_warm_and_exactly():
    rng = np.random.default_rng(0)
    p = _random_problem(rng)
    warm = ActiveSetWarmStart(DaqpSolver())
    first = warm.solve(p)
    second = warm.solve(p)
    assert warm.cold_solves == 1 and warm.warm_hits == 1
    assert second.status.startswith("optimal (verified")
    np.testing.assert_allclose(second.x, first.x, rtol=1e-7, atol=1e-8)


def test_bound_that_became_infinite_leaves_the_set():
    """An active row whose bound is later lifted to +inf must not poison the warm solve."""
    rng = np.random.default_rng(1)
    p = _random_problem(rng)
    warm, cold = ActiveSetWarmStart(DaqpSolver()), DaqpSolver()
    warm.solve(p)
    p.cu[3:] = np.inf
    p.lb[:] = -np.inf
    a, b = warm.solve(p), cold.solve(p)
    assert a.ok and np.all(np.isfinite(a.x))
    np.testing.assert_allclose(a.x, b.x, rtol=1e-6, atol=1e-7)


def test_disabled_warm_start_always_solves_cold():
    rng = np.random.default_rng(2)
    p = _random_problem(rng)
    solver = ActiveSetWarmStart(DaqpSolver(), enabled=False)
    for _ in range(3):
        assert solver.solve(p).ok
    assert solver.warm_hits == 0 and solver.cold_solves == 0
    assert solver.name == "daqp"


def test_probe_schedule_backs_off_to_the_cap():
    assert [k for k in range(-3, 320) if probe_due(k, 8, 64)] == [
        -3, -2, -1, 0, 8, 24, 56, 120, 184, 248, 312]
    assert [k for k in range(40) if probe_due(k, 8, 8)] == [0, 8, 16, 24, 32]


class _Scripted(ActiveSetWarmStart):
    """The warm attempt's outcome read from a script (True: accepted), every call logged."""

    def __init__(self, outcomes, **kw):
        super().__init__(DaqpSolver(), **kw)
        self.outcomes, self.attempted = iter(outcomes), []

    def _warm(self, p, ws):
        self.attempted.append(self.step)
        return p.g.copy() if next(self.outcomes) else None


def _run_scripted(solver, p, steps):
    for step in range(steps):
        solver.step = step
        solver.solve(p)


def test_skip_probe_and_retry_after_a_probe_success():
    """Attempts on steps 1-17 (16 misses, then the probe at the threshold), probes 8 and 16
    steps later; the second probe succeeds, so the run restarts 2 short of the threshold:
    the next three attempts (2 + that step's probe) fail and the skipping resumes."""
    p = _random_problem(np.random.default_rng(4))
    solver = _Scripted([False] * 18 + [True] + [False] * 20)
    _run_scripted(solver, p, 60)  # step 0 solves cold (nothing to warm-start from)
    assert solver.attempted == [*range(1, 18), 25, 41, 42, 43, 44, 52]
    assert solver.skipped == 60 - 1 - len(solver.attempted)


def test_two_successes_in_a_row_clear_the_run():
    p = _random_problem(np.random.default_rng(4))
    solver = _Scripted([False] * 17 + [True, True] + [False] * 17 + [True] * 10)
    _run_scripted(solver, p, 52)
    # the probe at 25 succeeds, so does 26: the run is cleared, and it takes 16 misses and
    # the probe at the threshold (steps 27-43) before the skipping resumes; 51: next probe
    assert solver.attempted[17:] == [25, 26, *range(27, 44), 51]
