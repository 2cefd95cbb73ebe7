"""Centroidal angular momentum regulation  w ‖k̇_G − k̇_des‖², k̇_des = −K k_G.

The rate of the angular momentum about the CoM equals the moment of the contact forces
about the CoM (gravity has none): k̇_G = Σ_j (p_cj − x_com) × f_cj, so the task is linear
in the corner forces and needs no Ȧ_G v term.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from anchorwbc.config.types import NonNegative
from anchorwbc.model import skew_row
from anchorwbc.qp.context import QPContext


@dataclass
class AngularMomentumTask:
    weight: NonNegative = 0.1
    gain: NonNegative = 10.0  # K [1/s]
    name: ClassVar[str] = "angular momentum"

    def residual(self, ctx: QPContext) -> tuple[slice, np.ndarray, np.ndarray] | None:
        lay, model = ctx.layout, ctx.model
        if not lay.stance:
            return None
        com = model.com
        arms = np.concatenate([ctx.corner_offsets(side) + (model.feet[side].pos - com)
                               for side in lay.stance])
        return lay.f, skew_row(arms), -self.gain * model.angular_momentum
