"""Eq. (20): contact forces in linearised (pyramidal) friction cones, and unilaterality.

Each corner force f = (fx, fy, fz) (world frame, flat ground: z is the contact normal)
satisfies ``|fx|`` ≤ μ' fz and ``|fy|`` ≤ μ' fz with μ' = μ/√2 (the pyramid inscribed in the Coulomb
cone of coefficient μ), and f_min ≤ fz ≤ f_max per corner.

Contact blending: each stance foot has a weight ``load`` ∈ [0, 1] from the gait schedule
(1 when fully in contact, ramping to 0 just before lift-off and from 0 after touchdown).
The foot's *total* normal force is bounded by F · load / (1 − load) (one extra row per
foot; F = m g / 2, a foot's share in double support): 0 at load 0, F at load ½, and growing
continuously without bound as load → 1, so neither end of the ramp makes the forces (and
with them the torques) jump, and a foot is unloaded before its contact constraint is
released.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from anchorwbc.model import GRAVITY
from anchorwbc.qp.context import QPContext
from anchorwbc.qp.layout import VariableLayout


@dataclass
class FrictionConstraint:
    mu: float = 0.7
    fz_min: float = 0.0  # N per corner
    fz_max: float = 2000.0  # N per corner
    foot_force_factor: float = 0.5  # foot_force_max = factor · m g [N]
    inscribed: bool = True
    name: str = "friction pyramids (20)"
    equality: bool = False

    def num_rows(self, layout: VariableLayout) -> int:
        return 4 * layout.num_corners + len(layout.stance)

    def fill(self, ctx: QPContext, rows: np.ndarray, lo: np.ndarray, hi: np.ndarray,
             first: bool = True) -> None:
        """The pyramid rows never change for a layout: written on the first fill only."""
        lay = ctx.layout
        n_pyr = 4 * lay.num_corners
        if first:
            self._write_rows(lay, rows)
            lo[:] = -np.inf
            hi[:n_pyr] = 0.0
        f_foot = self.foot_force_factor * ctx.model.mass * GRAVITY
        for k, side in enumerate(lay.stance):
            load = contact_load(ctx, side)
            hi[n_pyr + k] = f_foot * load / (1.0 - load) if load < 1.0 else np.inf

    def _write_rows(self, lay: VariableLayout, rows: np.ndarray) -> None:
        mu = self.mu / np.sqrt(2.0) if self.inscribed else self.mu
        f0 = lay.f.start
        for c in range(lay.num_corners):
            ix, iy, iz = f0 + 3 * c, f0 + 3 * c + 1, f0 + 3 * c + 2
            r = 4 * c
            rows[r, ix], rows[r, iz] = 1.0, -mu
            rows[r + 1, ix], rows[r + 1, iz] = -1.0, -mu
            rows[r + 2, iy], rows[r + 2, iz] = 1.0, -mu
            rows[r + 3, iy], rows[r + 3, iz] = -1.0, -mu
        n_pyr = 4 * lay.num_corners
        for k, side in enumerate(lay.stance):
            rows[n_pyr + k, lay.normal_forces(side)] = 1.0

    def fill_bounds(self, ctx: QPContext, lb: np.ndarray, ub: np.ndarray) -> None:
        for side in ctx.layout.stance:
            fz = ctx.layout.normal_forces(side)
            lb[fz] = self.fz_min * contact_load(ctx, side)
            ub[fz] = self.fz_max


def contact_load(ctx: QPContext, side: str) -> float:
    """The stance foot's contact-blending weight ``load`` of the step, clipped to [0, 1]."""
    return min(max(float(ctx.ref.load.get(side, 1.0)), 0.0), 1.0)
