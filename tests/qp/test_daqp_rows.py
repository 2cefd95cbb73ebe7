"""DAQP on the finite rows of the stack (anchorwbc.qp.solver.finite_rows) against DAQP on the
whole stack, on QPs recorded in a closed loop under Table I estimation noise: the cold
path that every noisy step takes (docs/performance.md, "Noisy states")."""

from __future__ import annotations

import numpy as np
import pytest

from anchorwbc.qp.active_set import ActiveSetWarmStart
from anchorwbc.qp.solver import DAQP_INF, DaqpSolver, QPProblem, finite_rows

daqp = pytest.importorskip("daqp", reason="DAQP is the default solver")


def _snapshot(p: QPProblem) -> dict:
    return {"n": p.n, "equality": p.equality.copy(), "g": p.g.copy(),
            "h_diag": p.h_diag.copy(), "h_rows": p.h_rows.copy(), "G": p.G.copy(),
            "limits": p.limits.copy()}


def _fill(p: QPProblem, s: dict) -> QPProblem:
    p.g[:], p.h_diag[:], p.h_rows[:] = s["g"], s["h_diag"], s["h_rows"]
    p.G[:], p.limits[:] = s["G"], s["limits"]
    return p


def _problem(s: dict) -> QPProblem:
    return _fill(QPProblem.allocate(s["n"], s["equality"], s["h_rows"].shape[0]), s)


@pytest.fixture(scope="module")
def noisy_qps() -> list[dict]:
    """The standard controller's QPs at every step of 0.15 s of the bench's walk at 1 kHz
    under Table I level-3 noise (their cold solves are what the noisy step pays)."""
    from anchorwbc.bench import bench_tree, noisy_tree, run_controller

    recorded: list[dict] = []
    solve = DaqpSolver.solve

    def recording(self, problem):
        recorded.append(_snapshot(problem))
        return solve(self, problem)

    mp = pytest.MonkeyPatch()
    mp.setattr(DaqpSolver, "solve", recording)
    try:
        run = run_controller("standard", noisy_tree(bench_tree(("standard",), seconds=0.1,
                                                               warmup=0.05), 3))
    finally:
        mp.undo()
    assert not run.fell and len(recorded) >= 100
    return recorded


def _full_stack(p: QPProblem) -> tuple[np.ndarray, np.ndarray]:
    """The reference form: every bound as DAQP's simple bound, every row, ±inf clipped."""
    n = p.n
    sense = np.zeros(p.G.shape[0], dtype=np.int32)
    sense[n:][p.equality] = 5
    x, _, flag, info = daqp.solve(p.hessian(), p.g, p.C, np.minimum(p.limits[1], DAQP_INF),
                                  np.maximum(p.limits[0], -DAQP_INF), sense, primal_tol=1e-7,
                                  iter_limit=2000)
    assert flag == 1
    return x, info["lam"]


def test_finite_rows_equal_full_stack_on_noisy_qps(noisy_qps):
    solver, dropped = DaqpSolver(), []
    for s in noisy_qps:
        p = _problem(s)
        res = solver.solve(p)
        x, lam = _full_stack(p)
        assert res.ok
        np.testing.assert_allclose(res.x, x, rtol=1e-12, atol=1e-12 * np.abs(x).max())
        # the multipliers come back in the full layout, zero on the rows DAQP never saw
        np.testing.assert_allclose(res.duals, lam, rtol=1e-9, atol=1e-9 * np.abs(lam).max())
        dropped.append(p.G.shape[0] - finite_rows(p.limits).shape[0])
    assert min(dropped) > 0  # the compression was exercised on every QP


def test_warm_start_on_noisy_qps_equals_cold(noisy_qps):
    """The verified warm start tried on every step (``skip_after`` beyond the run) on the
    noisy sequence: its guesses, the previous step's working sets, are mostly wrong there,
    and every answer still equals the cold solve's."""
    warm, cold = ActiveSetWarmStart(DaqpSolver(), skip_after=10**6), DaqpSolver()
    problems: dict[tuple, QPProblem] = {}
    for s in noisy_qps:
        key = (s["n"], s["G"].shape[0])  # one problem object per layout, as in the controller
        p = problems[key] = _fill(problems[key], s) if key in problems else _problem(s)
        a, b = warm.solve(p), cold.solve(p)
        assert a.ok and b.ok
        assert np.linalg.norm(a.x - b.x) <= 1e-6 * (1.0 + np.linalg.norm(b.x))
    assert warm.cold_solves > len(noisy_qps) // 2  # the guesses were wrong on most steps
    assert warm.skipped == 0


def test_one_sided_and_free_rows():
    """A bound with one finite side stays (with the other side at DAQP's ±1e30); a row free
    on both sides is left out; the answer and the multipliers equal the full stack's."""
    rng = np.random.default_rng(5)
    n = 6
    p = QPProblem.allocate(n, np.array([True, False, False, False]), num_cost_rows=3)
    p.h_diag[:] = rng.uniform(0.5, 2.0, n)
    p.h_rows[:] = rng.standard_normal((3, n))
    p.g[:] = 5.0 * rng.standard_normal(n)
    p.C[:] = rng.standard_normal((4, n))
    p.cl[0] = p.cu[0] = 0.3
    p.cl[1:], p.cu[1:] = -np.inf, [0.1, np.inf, -0.2]  # row 2 (stack index n + 2) is free
    p.lb[:2] = -0.05  # two one-sided bounds that bind
    rows = finite_rows(p.limits)
    assert rows.tolist() == [0, 1, n, n + 1, n + 3]
    res = DaqpSolver().solve(p)
    x, lam = _full_stack(p)
    np.testing.assert_allclose(res.x, x, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(res.duals, lam, rtol=1e-9, atol=1e-12)
    assert np.count_nonzero(res.duals[rows]) >= 2 and res.duals[n + 2] == 0.0


def test_no_finite_limit_is_the_unconstrained_minimum():
    rng = np.random.default_rng(2)
    n = 5
    p = QPProblem.allocate(n, np.zeros(2, bool), num_cost_rows=2)
    p.h_diag[:] = rng.uniform(0.5, 2.0, n)
    p.h_rows[:] = rng.standard_normal((2, n))
    p.g[:] = rng.standard_normal(n)
    p.C[:] = rng.standard_normal((2, n))
    p.cl[:], p.cu[:] = -np.inf, np.inf
    assert finite_rows(p.limits).shape == (0,)
    res = DaqpSolver().solve(p)
    assert res.ok
    np.testing.assert_allclose(res.x, -np.linalg.solve(p.hessian(), p.g), rtol=1e-10)
    assert res.duals is None or not np.any(res.duals)


def test_compiled_inputs_equal_numpy_bit_for_bit(noisy_qps, monkeypatch):
    """DAQP's inputs by one kernel call (anchorwbc.kernels.daqp_inputs) are NumPy's to the
    last bit (H = D + RᵀR, the finite rows, their clipped limits and senses), so the cold
    solves give the same x and multipliers, on the noisy QPs and on one with a NaN limit."""
    from anchorwbc import kernels
    from anchorwbc.qp import solver as solver_module

    if not (kernels.ENABLED and solver_module._inputs_kernel.AVAILABLE):
        pytest.skip("numba kernels off or NumPy's BLAS not found")
    cases = [_problem(s) for s in noisy_qps[::10]]
    odd = _problem(noisy_qps[0])
    odd.limits[1, odd.n + 3] = np.nan  # NaN passes through, as np.minimum lets it
    odd.limits[0, 0] = -np.inf
    for p in [*cases, odd]:
        out = {}
        for mode in (True, False):
            monkeypatch.setattr(kernels, "ENABLED", mode)
            inputs = [a.copy() for a in solver_module._inputs(p, *p.stacked())]
            res = DaqpSolver().solve(p) if p is not odd else None
            out[mode] = (inputs, res)
        for a, b in zip(out[True][0], out[False][0], strict=True):
            assert a.dtype == b.dtype and a.shape == b.shape
            assert np.array_equal(a, b, equal_nan=True)
        if out[True][1] is not None:
            assert np.array_equal(out[True][1].x, out[False][1].x)
            assert np.array_equal(out[True][1].duals, out[False][1].duals)
