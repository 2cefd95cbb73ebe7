"""One small interface over the QP solvers: DAQP (default, exact dual active set) and ProxQP.

A problem is  min ½ xᵀHx + gᵀx  s.t.  lb ≤ x ≤ ub,  cl ≤ C x ≤ cu, where rows with
``equality[i]`` set have cl = cu.  Infinite bounds are ±inf.  Every solve returns a
:class:`QPResult` with a status; no solver error propagates as an exception.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Protocol

import numpy as np

DAQP_INF = 1e30


@dataclass
class QPProblem:
    """Dense QP data (see module docstring); arrays are owned by the caller."""

    H: np.ndarray
    g: np.ndarray
    lb: np.ndarray
    ub: np.ndarray
    C: np.ndarray
    cl: np.ndarray
    cu: np.ndarray
    equality: np.ndarray  # bool (m,)


@dataclass(frozen=True)
class QPResult:
    x: np.ndarray
    ok: bool
    status: str
    solve_time_us: float
    iterations: int = -1


class QPSolver(Protocol):
    name: str

    def solve(self, problem: QPProblem) -> QPResult: ...


class DaqpSolver:
    """DAQP (Arnström, Bemporad, Axehill 2022): dual active-set, exact on convex QPs."""

    name = "daqp"

    def __init__(self, primal_tol: float = 1e-7, iter_limit: int = 2000) -> None:
        import daqp  # noqa: PLC0415 - import kept local so that the module loads without it

        self._daqp = daqp
        self.primal_tol = primal_tol
        self.iter_limit = iter_limit

    def solve(self, problem: QPProblem) -> QPResult:
        n = problem.H.shape[0]
        bu = np.concatenate([problem.ub, problem.cu])
        bl = np.concatenate([problem.lb, problem.cl])
        np.minimum(bu, DAQP_INF, out=bu)
        np.maximum(bl, -DAQP_INF, out=bl)
        sense = np.zeros(bu.shape[0], dtype=np.int32)
        sense[n:][problem.equality] = 5
        t0 = time.perf_counter()
        try:
            x, _, flag, info = self._daqp.solve(
                problem.H, problem.g, problem.C, bu, bl, sense,
                primal_tol=self.primal_tol, iter_limit=self.iter_limit,
            )
        except Exception as exc:  # a solver failure must never crash a run
            return QPResult(np.zeros(n), False, f"exception: {exc}", _us(t0))
        elapsed = _us(t0)
        ok = flag in (1, 2) and bool(np.all(np.isfinite(x)))
        return QPResult(np.asarray(x), ok, f"daqp exitflag {flag}", elapsed,
                        int(info.get("iterations", -1)) if isinstance(info, dict) else -1)


class ProxqpSolver:
    """ProxQP (proxsuite, dense backend): augmented-Lagrangian interior-free solver."""

    name = "proxqp"

    def __init__(self, eps_abs: float = 1e-9, max_iter: int = 10000) -> None:
        import proxsuite  # noqa: PLC0415

        self._proxsuite = proxsuite
        self.eps_abs = eps_abs
        self.max_iter = max_iter

    def solve(self, problem: QPProblem) -> QPResult:
        n = problem.H.shape[0]
        eq = problem.equality
        A, b = problem.C[eq], problem.cu[eq]
        Ci, lo, hi = problem.C[~eq], problem.cl[~eq], problem.cu[~eq]
        t0 = time.perf_counter()
        try:
            qp = self._proxsuite.proxqp.dense.QP(n, A.shape[0], Ci.shape[0], True)
            qp.settings.eps_abs = self.eps_abs
            qp.settings.eps_rel = 0.0
            qp.settings.max_iter = self.max_iter
            qp.settings.verbose = False
            big = 1e20
            qp.init(problem.H, problem.g, A, b, Ci, np.maximum(lo, -big), np.minimum(hi, big),
                    np.maximum(problem.lb, -big), np.minimum(problem.ub, big))
            qp.solve()
        except Exception as exc:
            return QPResult(np.zeros(n), False, f"exception: {exc}", _us(t0))
        elapsed = _us(t0)
        status = qp.results.info.status
        x = np.array(qp.results.x)
        ok = status == self._proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED and bool(
            np.all(np.isfinite(x)))
        return QPResult(x, ok, f"proxqp {status.name}", elapsed, int(qp.results.info.iter))


SOLVERS: dict[str, type] = {"daqp": DaqpSolver, "proxqp": ProxqpSolver}


def make_solver(name: str) -> QPSolver:
    """A solver by name: ``"daqp"`` (default) or ``"proxqp"``."""
    try:
        return SOLVERS[name]()
    except KeyError:
        raise ValueError(f"unknown QP solver {name!r}; choose one of {sorted(SOLVERS)}") from None


def _us(t0: float) -> float:
    return (time.perf_counter() - t0) * 1e6
