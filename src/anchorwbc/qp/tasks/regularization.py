"""Small Tikhonov terms that make the QP strictly convex (DAQP needs H ≻ 0)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from anchorwbc.qp.context import QPContext


@dataclass
class Regularization:
    """ε ‖x_block‖² on one block of variables (e.g. ``"f"``, ``"tau"``, ``"qdd"``)."""

    block: str
    weight: float
    name: str = "regularization"

    def residual(self, ctx: QPContext) -> tuple[slice, np.ndarray, np.ndarray] | None:
        cols = getattr(ctx.layout, self.block)
        k = cols.stop - cols.start
        if k == 0:
            return None
        return cols, np.eye(k), np.zeros(k)
