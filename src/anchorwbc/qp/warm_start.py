"""Exact warm start for a sequence of similar QPs: constraint screening with verification.

Most inequality rows of the whole-body QP (friction pyramids, torque limits) are inactive at
the optimum, yet a dense active-set solver pays for every row in its setup (DAQP factors
H and projects each row: O(m n²)).  :class:`ScreenedSolver` remembers, per problem object,
the inequality rows that were active (or within ``margin`` of their bound) at the previous
solution, and solves the QP with only the equality rows, those rows and the variable bounds.
It then *verifies* the solution against every dropped row:

* no dropped row is violated (tolerance ``tol`` + ``rtol``·|bound|) → the relaxed optimum is
  feasible for the full QP, hence its optimum (the relaxed problem has a superset feasible
  set and the same strictly convex cost), and it is returned;
* otherwise the violated rows are added and the QP is solved again (constraint
  generation), at most ``max_rounds`` times, after which the full problem is solved cold.

So the warm start never changes the answer beyond the solver's tolerances; it only skips
rows.  ``ScreenedSolver(inner, enabled=False)`` always solves the full problem (cold).

Before any solver call, a *KKT fast path* tries the previous solution's active set: it
solves the equality-constrained QP with the equality rows and the previously active
inequalities held at their bounds (Cholesky of H and of the Schur complement, LAPACK), and
accepts the result only if it is primal feasible for every row and bound and the
multipliers of the held inequalities have the sign of an active bound.  For a strictly
convex QP these are the KKT conditions of the full problem, so an accepted fast path is its
unique optimum.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.linalg import lapack

from anchorwbc.qp.solver import QPProblem, QPResult, QPSolver


class ScreenedSolver:
    """Wraps ``inner`` with constraint screening (see the module docstring)."""

    def __init__(self, inner: QPSolver, enabled: bool = True, margin: float = 0.05,
                 tol: float = 1e-7, rtol: float = 1e-9, max_rounds: int = 3) -> None:
        self.inner = inner
        self.name = f"{inner.name}+screening" if enabled else inner.name
        self.enabled = enabled
        self.margin, self.tol, self.rtol, self.max_rounds = margin, tol, rtol, max_rounds
        self._keep: dict[int, np.ndarray] = {}
        self._active: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = {}
        self.full_solves = 0
        self.rounds = 0
        self.fast_accepted = 0

    def solve(self, problem: QPProblem) -> QPResult:
        if not self.enabled:
            return self.inner.solve(problem)
        t0 = time.perf_counter()
        x = self._kkt(problem, self._active.get(id(problem), _EMPTY))
        if x is not None:
            self.fast_accepted += 1
            return QPResult(x, True, "KKT fast path (verified)", _us(t0), 0)
        ineq = ~problem.equality
        keep = self._keep.get(id(problem))
        if keep is None:
            keep = np.zeros_like(ineq)
        for _ in range(self.max_rounds):
            rows = problem.equality | keep
            result = self.inner.solve(_subproblem(problem, rows))
            self.rounds += 1
            if not result.ok:
                break
            cx = problem.C @ result.x
            violated = self._violated(problem, cx)
            violated &= ineq & ~rows
            if not violated.any():
                self._remember(problem, result.x, cx)
                return QPResult(result.x, True, result.status, _us(t0), result.iterations)
            keep = keep | violated
        self.full_solves += 1
        result = self.inner.solve(problem)
        if result.ok:
            self._remember(problem, result.x, problem.C @ result.x)
        return QPResult(result.x, result.ok, result.status, _us(t0), result.iterations)

    def reset(self) -> None:
        self._keep.clear()
        self._active.clear()

    def _remember(self, p: QPProblem, x: np.ndarray, cx: np.ndarray) -> None:
        ineq = ~p.equality
        self._keep[id(p)] = self._near(p, cx) & ineq
        tight = 1e-6
        up_r = ineq & np.isfinite(p.cu) & (np.abs(cx - p.cu) <= tight * (1.0 + np.abs(p.cu)))
        lo_r = ineq & ~up_r & np.isfinite(p.cl) & (
            np.abs(cx - p.cl) <= tight * (1.0 + np.abs(p.cl)))
        up_b = np.isfinite(p.ub) & (np.abs(x - p.ub) <= tight * (1.0 + np.abs(p.ub)))
        lo_b = ~up_b & np.isfinite(p.lb) & (np.abs(x - p.lb) <= tight * (1.0 + np.abs(p.lb)))
        self._active[id(p)] = (np.flatnonzero(up_r), np.flatnonzero(lo_r),
                               np.flatnonzero(up_b), np.flatnonzero(lo_b))

    def _kkt(self, p: QPProblem, active) -> np.ndarray | None:
        """The equality-constrained optimum with ``active`` held, if it satisfies the KKT
        conditions of the full problem (see the module docstring), else None."""
        up_r, lo_r, up_b, lo_b = active
        n = p.H.shape[0]
        eq = p.equality
        a = np.concatenate([p.C[eq], p.C[up_r], p.C[lo_r], _unit_rows(n, up_b),
                            _unit_rows(n, lo_b)])
        b = np.concatenate([p.cu[eq], p.cu[up_r], p.cl[lo_r], p.ub[up_b], p.lb[lo_b]])
        chol, info = lapack.dpotrf(p.H, lower=1, clean=0)
        if info != 0:
            return None
        rhs = np.empty((n, a.shape[0] + 1))
        rhs[:, 0] = p.g
        rhs[:, 1:] = a.T
        sol, info = lapack.dpotrs(chol, rhs, lower=1)
        if info != 0:
            return None
        x0, y = -sol[:, 0], sol[:, 1:]
        schur, info = lapack.dpotrf(a @ y, lower=1, clean=0)
        if info != 0:
            return None
        lam, info = lapack.dpotrs(schur, a @ x0 - b, lower=1)
        if info != 0 or not np.all(np.isfinite(lam)):
            return None
        x = x0 - y @ lam
        k0 = int(eq.sum())
        k1, k2 = k0 + up_r.size, k0 + up_r.size + lo_r.size
        k3 = k2 + up_b.size
        tol = self.rtol * (1.0 + float(np.abs(lam).max(initial=0.0)))
        if (np.any(lam[k0:k1] < -tol) or np.any(lam[k1:k2] > tol)
                or np.any(lam[k2:k3] < -tol) or np.any(lam[k3:] > tol)):
            return None
        cx = p.C @ x
        ineq = ~p.equality
        if np.any(self._violated(p, cx) & ineq):
            return None
        if np.any(x - p.ub > self.tol + self.rtol * np.abs(p.ub)) or np.any(
                p.lb - x > self.tol + self.rtol * np.abs(p.lb)):
            return None
        self._remember(p, x, cx)
        return x

    def _violated(self, p: QPProblem, cx: np.ndarray) -> np.ndarray:
        """Rows outside their bounds by more than tol + rtol·|bound| (infinite bounds never
        bind: inf − x = inf is not below a finite slack... and x − inf = −inf is)."""
        up = cx - p.cu > self.tol + self.rtol * np.abs(p.cu)
        lo = p.cl - cx > self.tol + self.rtol * np.abs(p.cl)
        return up | lo

    def _near(self, p: QPProblem, cx: np.ndarray) -> np.ndarray:
        """Rows within ``margin`` × (1 + |bound|) of a finite bound: kept for the next step."""
        up = (p.cu - cx <= self.margin * (1.0 + np.abs(p.cu))) & np.isfinite(p.cu)
        lo = (cx - p.cl <= self.margin * (1.0 + np.abs(p.cl))) & np.isfinite(p.cl)
        return up | lo


_EMPTY = (np.zeros(0, dtype=int),) * 4


def _unit_rows(n: int, idx: np.ndarray) -> np.ndarray:
    rows = np.zeros((idx.size, n))
    rows[np.arange(idx.size), idx] = 1.0
    return rows


def _subproblem(p: QPProblem, rows: np.ndarray) -> QPProblem:
    if rows.all():
        return p
    return QPProblem(H=p.H, g=p.g, lb=p.lb, ub=p.ub, C=p.C[rows], cl=p.cl[rows],
                     cu=p.cu[rows], equality=p.equality[rows])


def _us(t0: float) -> float:
    return (time.perf_counter() - t0) * 1e6
