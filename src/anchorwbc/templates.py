"""Reduced-order template models of the paper's hierarchy (Fig. 2).

* :class:`LipModel` — the linear inverted pendulum Σ3 of eq. (2): state x3 = [p, v] (CoM
  position and velocity [m, m/s], p_z at the constant height h above the ground), input
  u3 = the CoP (ZMP) in the ground plane [m], output y3 = p.
* :class:`ComIntegrator` — the single-integrator CoM model Σ2 of eq. (3): x2' = u2, y2 = x2
  [m], u2 [m/s].
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from anchorwbc.model import GRAVITY


@dataclass(frozen=True)
class LipModel:
    """Σ3 (eq. 2): p̈_xy = (g/h)(p_xy − u3), p_z = h, with state x3 = [p (3), v (3)]."""

    height: float  # h [m], CoM height above the ground
    gravity: float = GRAVITY

    @property
    def omega(self) -> float:
        """Natural frequency sqrt(g/h) [1/s]."""
        return float(np.sqrt(self.gravity / self.height))

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(A_lip, B_lip, C_lip) of eq. (2) for x3 = [p, v] in R^6, u3 in R^2, y3 = p."""
        w2 = self.gravity / self.height
        a = np.zeros((6, 6))
        a[0:3, 3:6] = np.eye(3)
        a[3, 0] = a[4, 1] = w2
        b = np.zeros((6, 2))
        b[3, 0] = b[4, 1] = -w2
        c = np.hstack([np.eye(3), np.zeros((3, 3))])
        return a, b, c

    def acceleration(self, p: np.ndarray, zmp: np.ndarray) -> np.ndarray:
        """CoM acceleration [m/s^2] of eq. (2) for CoM position p and ZMP (2,)."""
        acc = np.zeros(3)
        acc[0:2] = (self.gravity / self.height) * (np.asarray(p)[0:2] - np.asarray(zmp))
        return acc

    def zmp(self, p: np.ndarray, acc: np.ndarray) -> np.ndarray:
        """The ZMP (2,) [m] that produces CoM acceleration ``acc`` at position ``p``."""
        return np.asarray(p)[0:2] - (self.height / self.gravity) * np.asarray(acc)[0:2]


@dataclass
class ComIntegrator:
    """Σ2 (eq. 3): x2' = u2, integrated exactly over a control period (zero-order hold)."""

    x2: np.ndarray = field(default_factory=lambda: np.zeros(3))  # m

    def step(self, u2: np.ndarray, dt: float) -> np.ndarray:
        """Advance by ``dt`` [s] with constant input ``u2`` [m/s]; returns the new x2."""
        self.x2 = self.x2 + dt * np.asarray(u2, dtype=float)
        return self.x2

    @property
    def y2(self) -> np.ndarray:
        return self.x2
