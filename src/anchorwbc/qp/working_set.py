"""The working set of the warm start and its range-space candidate
(:mod:`anchorwbc.qp.active_set`, whose docstring gives the method).

A working set W is a set of indices into a problem's stack [bounds; rows] (see
:meth:`~anchorwbc.qp.solver.QPProblem.stacked`): its equality rows, then the active
inequalities with their side.  Its candidate solves min ½ xᵀHx + gᵀx s.t. A_W x = b_W by
the Schur complement S = A_W H⁻¹ A_Wᵀ (:mod:`anchorwbc.qp.range_space`).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import lapack

from anchorwbc.qp.range_space import InverseHessian

_dposv = lapack.dposv


class WorkingSet:
    """The working set of one problem, as indices into its stack [bounds; rows] (see
    :meth:`~anchorwbc.qp.solver.QPProblem.stacked`): equality rows first, then the active
    inequalities with their side (+1 upper, −1 lower)."""

    __slots__ = ("index", "side", "sign", "limit", "neq")

    def __init__(self, eq_index: np.ndarray, active: np.ndarray, side: np.ndarray,
                 size: int) -> None:
        self.neq = eq_index.shape[0]  # the equality rows come first
        self.index = np.concatenate([eq_index, active])
        self.side = np.concatenate([np.ones(eq_index.shape[0]), side])
        # the sign an inequality multiplier must have (0: equality rows, any sign)
        self.sign = np.concatenate([np.zeros(eq_index.shape[0]), side])
        # position of each entry's bound in the flattened (2, size) limits
        self.limit = self.index + np.where(self.side > 0, size, 0)

    def without(self, drop: np.ndarray, size: int) -> WorkingSet:
        """The set without the entries flagged in ``drop`` (never an equality row)."""
        keep = ~drop | (self.sign == 0.0)
        neq = int(np.count_nonzero(self.sign[keep] == 0.0))
        return WorkingSet(self.index[keep][:neq], self.index[keep][neq:],
                           self.side[keep][neq:], size)

    def same_as(self, other: WorkingSet) -> bool:
        return np.array_equal(self.index, other.index) and np.array_equal(self.side, other.side)


def candidate(hinv: InverseHessian, stack: np.ndarray, g: np.ndarray, ws: WorkingSet,
               b: np.ndarray) -> tuple[np.ndarray, ...] | None:
    """The range-space candidate of working set ``ws`` (limits ``b``): its rows A_W, the
    Cholesky factor of S = A_W H⁻¹ A_Wᵀ, x, y = g + A_Wᵀν and ν (module
    :mod:`~anchorwbc.qp.range_space`); None if S is not positive definite."""
    a = stack[ws.index]
    s, ahg = hinv.quad(a, g)
    chol, nu, info = _dposv(s, -b - ahg, lower=1)
    if info != 0:
        return None
    y = g + a.T.dot(nu)
    return a, chol, hinv.solution(y, nu), y, nu
