"""Eq. (20): contact forces in linearised (pyramidal) friction cones, and unilaterality.

Each corner force f = (fx, fy, fz) (world frame, flat ground: z is the contact normal)
satisfies |fx| ≤ μ' fz and |fy| ≤ μ' fz with μ' = μ/√2 (the pyramid inscribed in the Coulomb
cone of coefficient μ), and f_min ≤ fz ≤ load · f_max, where ``load`` ∈ [0, 1] is the
contact-blending weight of the foot (1 when fully in contact).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from anchorwbc.qp.context import QPContext
from anchorwbc.qp.layout import VariableLayout


@dataclass
class FrictionConstraint:
    mu: float = 0.7
    fz_min: float = 0.0  # N per corner
    fz_max: float = 2000.0  # N per corner
    inscribed: bool = True
    name: str = "friction pyramids (20)"
    equality: bool = False

    def num_rows(self, layout: VariableLayout) -> int:
        return 4 * layout.num_corners

    def fill(self, ctx: QPContext, rows: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> None:
        mu = self.mu / np.sqrt(2.0) if self.inscribed else self.mu
        f0 = ctx.layout.f.start
        for c in range(ctx.layout.num_corners):
            ix, iy, iz = f0 + 3 * c, f0 + 3 * c + 1, f0 + 3 * c + 2
            r = 4 * c
            rows[r, ix], rows[r, iz] = 1.0, -mu
            rows[r + 1, ix], rows[r + 1, iz] = -1.0, -mu
            rows[r + 2, iy], rows[r + 2, iz] = 1.0, -mu
            rows[r + 3, iy], rows[r + 3, iz] = -1.0, -mu
        lo[:] = -np.inf
        hi[:] = 0.0

    def fill_bounds(self, ctx: QPContext, lb: np.ndarray, ub: np.ndarray) -> None:
        for side in ctx.layout.stance:
            load = float(np.clip(ctx.refs.load.get(side, 1.0), 0.0, 1.0))
            fz = np.arange(ctx.layout.foot_forces(side).start + 2,
                           ctx.layout.foot_forces(side).stop, 3)
            lb[fz] = self.fz_min * load
            ub[fz] = self.fz_max * load
