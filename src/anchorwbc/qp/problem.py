"""Assembly of the whole-body QP from tasks and constraints, built once per contact structure.

A :class:`WholeBodyQP` owns preallocated arrays for one :class:`~anchorwbc.qp.layout.VariableLayout`
(a stance set and formulation) and refills them in place every control step.

Cost.  The tasks' terms Σ_k w_k ‖A_k x − b_k‖² are kept in the *structured* form
½ xᵀHx + gᵀx with H = diag(h) + RᵀR: identity tasks (A_k = I on a block of variables, such
as the posture task and the regularisations) add 2w_k to the diagonal h, every other task
contributes its rows √(2w_k) A_k to R (r ≈ 10-15 rows in all) and g = −Σ 2w_k A_kᵀ b_k.
The dense H (n × n) is never formed on the hot path; the warm-started solver
(:mod:`anchorwbc.qp.active_set`) works with R directly, and a cold solver forms H on demand.

Constraints.  Each block writes the same entries of its rows every step (its sparsity
pattern is fixed by the layout), so the rows are zeroed once, when the QP is built; the
variable bounds likewise start at ±inf and each bound constraint rewrites its own entries.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from anchorwbc.qp.constraints.base import BoundConstraint, Constraint
from anchorwbc.qp.context import QPContext
from anchorwbc.qp.fused_cost import FusedCost
from anchorwbc.qp.fused_rows import FusedRows
from anchorwbc.qp.layout import VariableLayout
from anchorwbc.qp.solver import QPProblem
from anchorwbc.qp.tasks.base import Task


class WholeBodyQP:
    """The QP data for one layout; :meth:`~WholeBodyQP.assemble` refills it in place."""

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
        self._blocks: list[tuple[Constraint, slice]] = []
        row = 0
        for con in self.constraints:
            k = con.num_rows(layout)
            self._blocks.append((con, slice(row, row + k)))
            row += k
        equality = np.zeros(row, dtype=bool)
        for con, rows in self._blocks:
            equality[rows] = con.equality
        self._first = True
        self._diag_key: tuple | None = None
        self._cost_rows: dict[tuple, tuple] = {}  # term structure -> buffers (_cost_buffers)
        # the default task set's cost in one compiled call, when it qualifies (else None)
        self.fused = FusedCost.for_tasks(self.tasks, layout)
        # the default constraint blocks' per-step entries in one compiled call (else None)
        self.fused_rows = FusedRows.for_blocks(self._blocks, self.bounds, layout)
        self.problem = QPProblem.allocate(layout.n, equality, num_cost_rows=0)

    def assemble(self, ctx: QPContext) -> QPProblem:
        p = self.problem
        self._assemble_cost(ctx, p)
        first = self._first
        self._first = False
        if not first and self.fused_rows is not None and self.fused_rows.fill(ctx, p):
            return p
        for con, rows in self._blocks:
            con.fill(ctx, p.C[rows], p.cl[rows], p.cu[rows], first)
        for bound in self.bounds:  # like the rows: the same entries every step
            bound.fill_bounds(ctx, p.lb, p.ub)
        return p

    def _assemble_cost(self, ctx: QPContext, p: QPProblem) -> None:
        """h, R and g of the structured cost (see the module docstring).

        The rows R, their scales √(2w) and the stacked targets live in buffers kept per term
        structure (which tasks contribute rows, on which columns, how many): each task
        rewrites its own block every step and the rest of its rows stays zero, like the
        constraint blocks.  :attr:`fused` writes the same arrays for the default task set
        (:mod:`anchorwbc.qp.fused_cost`) where it applies."""
        g = p.g
        g.fill(0.0)
        fused = self.fused.terms(ctx) if self.fused is not None else None
        if fused is not None:
            key, diag_terms, args = fused
            rows, scale, target, _ = self._buffers(key, p.n)
            self.fused.write(g, rows, target, scale, args)
            self._finish_cost(p, rows, diag_terms)
            return
        terms = []
        diag_terms = []
        for task in self.tasks:
            if task.weight == 0.0:
                continue
            term = task.residual(ctx)
            if term is None:
                continue
            cols, a, b = term
            w2 = 2.0 * task.weight
            if a is None:  # identity: the term is w ‖x[cols] − b‖² (b None: b = 0)
                diag_terms.append((cols.start, cols.stop, w2))
                if b is not None:
                    g[cols] -= w2 * b
            else:
                terms.append((cols, a, b, w2))
        key = tuple((cols.start, cols.stop, a.shape[0], w2) for cols, a, _, w2 in terms)
        rows, scale, target, spans = self._buffers(key, p.n)
        for (i, j, sw), (cols, a, b, _) in zip(spans, terms, strict=True):
            np.multiply(a, sw, out=rows[i:j, cols])
            target[i:j] = b
        if terms:  # g −= Σ 2w Aᵀb = Rᵀ (√(2w) b)
            g -= rows.T.dot(scale * target)
        self._finish_cost(p, rows, tuple(diag_terms))

    def _buffers(self, key: tuple, n: int) -> tuple:
        """The buffers of one term structure (:func:`_cost_buffers`), made on first use."""
        buffers = self._cost_rows.get(key)
        if buffers is None:
            buffers = self._cost_rows[key] = _cost_buffers(key, n)
        return buffers

    def _finish_cost(self, p: QPProblem, rows: np.ndarray, key: tuple) -> None:
        """R into the problem; the diagonal D from the identity terms ``key`` of (start,
        stop, 2w)."""
        p.h_rows = rows
        if key != self._diag_key:  # the diagonal only changes with the identity terms
            p.h_diag.fill(0.0)
            for start, stop, w2 in key:
                p.h_diag[start:stop] += w2
            self._diag_key = key

    def torques(self, ctx: QPContext, x: np.ndarray) -> np.ndarray:
        """Joint torques [N m] of a solution x: τ = T x + t0 of
        :meth:`~anchorwbc.qp.context.QPContext.tau_affine` (x[τ] when τ is a decision
        variable, else the actuated rows of (17))."""
        return ctx.torques(x)


def _cost_buffers(key: tuple, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, list]:
    """(R zeroed (r, n), √(2w) per row, target buffer (r,), each term's (first row, last
    row + 1, √(2w))) for a term structure ``key`` of (col start, col stop, rows, 2w)."""
    nrows = sum(k for _, _, k, _ in key)
    scale, spans, i = np.empty(nrows), [], 0
    for _, _, k, w2 in key:
        sw = math.sqrt(w2)
        scale[i:i + k] = sw
        spans.append((i, i + k, sw))
        i += k
    return np.zeros((nrows, n)), scale, np.empty(nrows), spans
