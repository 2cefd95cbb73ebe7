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
"""

from __future__ import annotations

import time

import numpy as np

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
        self.full_solves = 0
        self.rounds = 0

    def solve(self, problem: QPProblem) -> QPResult:
        if not self.enabled:
            return self.inner.solve(problem)
        t0 = time.perf_counter()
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
                self._keep[id(problem)] = self._near(problem, cx) & ineq
                return QPResult(result.x, True, result.status, _us(t0), result.iterations)
            keep = keep | violated
        self.full_solves += 1
        result = self.inner.solve(problem)
        if result.ok:
            self._keep[id(problem)] = self._near(problem, problem.C @ result.x) & ineq
        return QPResult(result.x, result.ok, result.status, _us(t0), result.iterations)

    def reset(self) -> None:
        self._keep.clear()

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


def _subproblem(p: QPProblem, rows: np.ndarray) -> QPProblem:
    if rows.all():
        return p
    return QPProblem(H=p.H, g=p.g, lb=p.lb, ub=p.ub, C=p.C[rows], cl=p.cl[rows],
                     cu=p.cu[rows], equality=p.equality[rows])


def _us(t0: float) -> float:
    return (time.perf_counter() - t0) * 1e6
