"""The constraint protocol: a block of rows lo ≤ C_block x ≤ hi, or variable bounds."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from anchorwbc.qp.context import QPContext
from anchorwbc.qp.layout import VariableLayout


class Constraint(Protocol):
    """A block of linear rows of the QP.  ``equality`` blocks have lo = hi.

    ``fill`` writes the block in place every step.  The rows are zeroed once, when the QP is
    built, and are *not* cleared between steps: a block must write the same entries every
    step (its sparsity pattern is fixed by the layout).  ``first`` is set on the first fill
    of a QP, so that entries that never change (e.g. the friction pyramids) are written
    once; the bounds ``lo``/``hi`` are refreshed every step."""

    name: str
    equality: bool

    def num_rows(self, layout: VariableLayout) -> int: ...

    def fill(self, ctx: QPContext, rows: np.ndarray, lo: np.ndarray, hi: np.ndarray,
             first: bool) -> None:
        """Write the block (``rows`` is a (k, n) view of C, see above)."""


class BoundConstraint(Protocol):
    """Simple bounds on some decision variables.  ``fill_bounds`` writes the same entries of
    ``lb``/``ub`` every step (they start at ∓inf and are not reset between steps)."""

    name: str

    def fill_bounds(self, ctx: QPContext, lb: np.ndarray, ub: np.ndarray) -> None: ...
