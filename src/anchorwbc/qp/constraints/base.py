"""The constraint protocol: a block of rows lo ≤ C_block x ≤ hi, or variable bounds."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from anchorwbc.qp.context import QPContext
from anchorwbc.qp.layout import VariableLayout


class Constraint(Protocol):
    """A block of linear rows of the QP.  ``equality`` blocks have lo = hi.

    A constraint whose matrix never changes for a layout may set ``static_matrix = True``;
    its ``fill`` then takes a ``first`` flag and need only write the rows when it is set
    (the bounds ``lo``/``hi`` are still refreshed every step)."""

    name: str
    equality: bool

    def num_rows(self, layout: VariableLayout) -> int: ...

    def fill(self, ctx: QPContext, rows: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> None:
        """Write the block (``rows`` is a zeroed (k, n) view of C)."""


class BoundConstraint(Protocol):
    """Simple bounds on some decision variables."""

    name: str

    def fill_bounds(self, ctx: QPContext, lb: np.ndarray, ub: np.ndarray) -> None: ...
