"""Assembly of the whole-body QP from tasks and constraints, built once per contact structure.

A :class:`WholeBodyQP` owns preallocated arrays for one :class:`VariableLayout` (a stance
set and formulation).  Each control step it zeroes and refills them in place from the
tasks (cost  Σ_k w_k ‖A_k x − b_k‖² , i.e. H = 2 Σ w AᵀA, g = −2 Σ w Aᵀb) and the constraint
blocks, and hands them to the solver.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from anchorwbc.qp.constraints.base import BoundConstraint, Constraint
from anchorwbc.qp.context import QPContext
from anchorwbc.qp.layout import VariableLayout
from anchorwbc.qp.solver import QPProblem
from anchorwbc.qp.tasks.base import Task


class WholeBodyQP:
    """The QP data for one layout; :meth:`assemble` refills it in place."""

    def __init__(
        self,
        layout: VariableLayout,
        constraints: Sequence[Constraint],
        bounds: Sequence[BoundConstraint],
        tasks: Sequence[Task],
    ) -> None:
        self.layout = layout
        self.constraints = list(constraints)
        self.bounds = list(bounds)
        self.tasks = list(tasks)
        n = layout.n
        self._blocks: list[tuple[Constraint, slice]] = []
        row = 0
        for con in self.constraints:
            k = con.num_rows(layout)
            self._blocks.append((con, slice(row, row + k)))
            row += k
        m = row
        equality = np.zeros(m, dtype=bool)
        for con, rows in self._blocks:
            equality[rows] = con.equality
        self._first = True
        self.problem = QPProblem(
            H=np.zeros((n, n)), g=np.zeros(n), lb=np.full(n, -np.inf), ub=np.full(n, np.inf),
            C=np.zeros((m, n)), cl=np.zeros(m), cu=np.zeros(m), equality=equality,
        )

    def _diag_view(self, cols: slice) -> np.ndarray:
        """Writable view of the diagonal entries H[i, i] for i in ``cols``."""
        n = self.problem.H.shape[0]
        return self.problem.H.reshape(-1)[cols.start * (n + 1):cols.stop * (n + 1):n + 1]

    def assemble(self, ctx: QPContext) -> QPProblem:
        p = self.problem
        p.H.fill(0.0)
        p.g.fill(0.0)
        for task in self.tasks:
            if task.weight == 0.0:
                continue
            term = task.residual(ctx)
            if term is None:
                continue
            cols, a, b = term
            w2 = 2.0 * task.weight
            if a is None:  # identity: the term is w ‖x[cols] − b‖²
                self._diag_view(cols)[:] += w2
                p.g[cols] -= w2 * b
            else:
                p.H[cols, cols] += w2 * (a.T @ a)
                p.g[cols] -= w2 * (a.T @ b)
        for con, rows in self._blocks:
            if getattr(con, "static_matrix", False):
                con.fill(ctx, p.C[rows], p.cl[rows], p.cu[rows], first=self._first)
            else:
                p.C[rows].fill(0.0)
                con.fill(ctx, p.C[rows], p.cl[rows], p.cu[rows])
        self._first = False
        p.lb.fill(-np.inf)
        p.ub.fill(np.inf)
        for bound in self.bounds:
            bound.fill_bounds(ctx, p.lb, p.ub)
        return p
