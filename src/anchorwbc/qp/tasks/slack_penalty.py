"""Exact penalty on the passivity slack s ≥ 0 [W]:  ρ s + w s²  (ρ [1/W], w [1/W²]).

Written as the identity term w ‖s − b‖² with b = −ρ/(2w), which expands to
w s² + ρ s + ρ²/(4w): a constant away from ρ s + w s².  With s ≥ 0 and ρ larger than the
passivity row's multiplier the optimum has s = 0 exactly (an exact penalty); w > 0 keeps the
Hessian's diagonal positive (DAQP and the structured warm start need H ≻ 0).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from anchorwbc.qp.context import QPContext


@dataclass
class SlackPenalty:
    linear: float = 1e6  # ρ [1/W]
    weight: float = 1.0  # w [1/W²]
    name: str = "passivity slack penalty"

    def residual(self, ctx: QPContext) -> tuple[slice, None, np.ndarray] | None:
        cols = ctx.layout.slack
        if cols.stop == cols.start:
            return None
        return cols, None, np.array([-self.linear / (2.0 * self.weight)])
