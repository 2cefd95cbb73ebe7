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
        if self.block == "tau" and not ctx.layout.with_tau:
            t, t0 = ctx.tau_affine()  # ε‖T x + t0‖²
            return slice(0, ctx.layout.n), t, -t0
        cols = getattr(ctx.layout, self.block)
        if cols.stop == cols.start:
            return None
        return cols, None, None
