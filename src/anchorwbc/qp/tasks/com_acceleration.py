"""CoM acceleration task of the standard QP (eq. 22):  w ‖Σ f / m + g − ẍ_com^des‖².

By Newton's law for the whole robot, m ẍ_com = Σ_j f_cj + m g, so with the dynamics (17)
enforced the CoM acceleration is linear in the contact forces alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from anchorwbc.model import GRAVITY
from anchorwbc.qp.context import QPContext


@dataclass
class ComAccelerationTask:
    weight: float = 1e3
    name: str = "CoM acceleration (22)"

    def residual(self, ctx: QPContext) -> tuple[slice, np.ndarray, np.ndarray] | None:
        if ctx.refs.com_acc_des is None or not ctx.layout.stance:
            return None
        m = ctx.model.mass
        a = np.tile(np.eye(3) / m, (1, ctx.layout.num_corners))
        b = np.asarray(ctx.refs.com_acc_des) + np.array([0.0, 0.0, GRAVITY])
        return ctx.layout.f, a, b
