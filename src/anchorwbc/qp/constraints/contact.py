"""Eq. (19): stance soles fixed in place,  J_foot v̇ + J̇_foot v = 0  (6 rows per foot).

The sole's full 6-DoF motion is constrained (one rigid-body constraint per foot), not three
rows per corner: the twelve corner rows of a foot have rank 6 and become inconsistent as
soon as the foot rotates, which makes active-set solvers fail.  The forces still act at the
four corners.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from anchorwbc.qp.context import QPContext
from anchorwbc.qp.layout import VariableLayout


@dataclass
class ContactConstraint:
    name: str = "contacts (19)"
    equality: bool = True

    def num_rows(self, layout: VariableLayout) -> int:
        return 6 * len(layout.stance)

    def fill(self, ctx: QPContext, rows: np.ndarray, lo: np.ndarray, hi: np.ndarray,
             first: bool = False) -> None:
        lay = ctx.layout
        for k, side in enumerate(lay.stance):
            foot = ctx.model.feet[side]
            r = slice(6 * k, 6 * k + 6)
            rows[r, lay.qdd] = foot.jac
            lo[r] = -foot.jdot_v
            hi[r] = -foot.jdot_v
