"""Centroidal angular momentum regulation  w ‖k̇_G − k̇_des‖², k̇_des = −K k_G.

The rate of the angular momentum about the CoM equals the moment of the contact forces
about the CoM (gravity has none): k̇_G = Σ_j (p_cj − x_com) × f_cj, so the task is linear
in the corner forces and needs no Ȧ_G v term.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from anchorwbc import kernels
from anchorwbc.kernels import tasks as _tasks
from anchorwbc.model import skew_row
from anchorwbc.qp.context import QPContext
from anchorwbc.types import NonNegative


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
        if kernels.ENABLED and _tasks.AVAILABLE:
            offsets, rows = arm_blocks(model, lay)
            foot_pos = np.array([model.feet[side].pos for side in lay.stance])
            return (lay.f, _tasks.contact_moment_rows(offsets, rows, foot_pos, com),
                    -self.gain * model.angular_momentum)
        arms = np.concatenate([ctx.corner_offsets(side) + (model.feet[side].pos - com)
                               for side in lay.stance])
        return lay.f, skew_row(arms), -self.gain * model.angular_momentum


def arm_blocks(model, lay) -> tuple[np.ndarray, np.ndarray]:
    """(the model's stacked contact-point offsets, each stance foot's rows in it (k, 2)) for
    :func:`anchorwbc.kernels.tasks.contact_moment_rows`; cached on the model per stance."""
    cache = model.__dict__.setdefault("_arm_blocks", {})
    blocks = cache.get(lay.stance)
    if blocks is None:
        base = model.corner_offsets_stack
        rows = np.array([model.corner_rows[side] for side in lay.stance], dtype=np.int64)
        blocks = cache[lay.stance] = (base, rows.reshape(len(lay.stance), 2))
    return blocks
