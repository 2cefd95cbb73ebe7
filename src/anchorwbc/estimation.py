"""State estimation between the world and the controller.

The world reads out the true state; an estimator turns it into what the controller sees.
:class:`PerfectEstimator` passes it through; :class:`NoisyEstimator` adds the paper's
Table I disturbance: independent Gaussian noise on the floating base's position (σ_p [m]),
orientation (a random rotation vector of per-axis σ_r [rad], applied in the base frame) and
linear velocity (σ_v [m/s], world frame).  Joint angles and rates are exact.  The noise is
drawn from the estimator's own seeded generator, once per control step.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Literal

import mujoco
import numpy as np

from anchorwbc.config.types import NonNegative, NonNegativeInt
from anchorwbc.world import RobotState


@dataclass(frozen=True)
class EstimatorConfig:
    """What the controller sees (section ``estimator`` of the configuration tree).

    ``kind``: ``perfect`` (the true state) or ``noisy`` (:class:`NoisyEstimator` with the
    standard deviations ``sigma_p`` [m], ``sigma_r`` [rad], ``sigma_v`` [m/s] and its own
    generator seeded with ``seed``)."""

    kind: Literal["perfect", "noisy"] = "perfect"
    sigma_p: NonNegative = 0.0  # m
    sigma_r: NonNegative = 0.0  # rad
    sigma_v: NonNegative = 0.0  # m/s
    seed: NonNegativeInt = 0


def make_estimator(config: EstimatorConfig) -> NoisyEstimator | None:
    """The estimator of ``config``; None for the perfect one (the true state passes)."""
    if config.kind == "perfect":
        return None
    return NoisyEstimator(config.sigma_p, config.sigma_r, config.sigma_v, seed=config.seed)


class PerfectEstimator:
    name = "perfect"

    def __call__(self, state: RobotState) -> RobotState:
        return state


@dataclass
class NoisyEstimator:
    """Gaussian floating-base noise (Table I); standard deviations in SI units."""

    sigma_p: float  # m
    sigma_r: float  # rad
    sigma_v: float  # m/s
    seed: int = 0
    name: str = "noisy"

    def __post_init__(self) -> None:
        if min(self.sigma_p, self.sigma_r, self.sigma_v) < 0:
            raise ValueError("noise standard deviations must be non-negative")
        self.rng = np.random.default_rng(self.seed)

    def __call__(self, state: RobotState) -> RobotState:
        q, v = state.q.copy(), state.v.copy()
        noise = self.rng.standard_normal(9)
        q[0:3] += self.sigma_p * noise[0:3]
        dq = np.zeros(4)
        mujoco.mju_axisAngle2Quat(dq, *_axis_angle(self.sigma_r * noise[3:6]))
        quat = np.zeros(4)
        mujoco.mju_mulQuat(quat, q[3:7], dq)
        q[3:7] = quat / np.linalg.norm(quat)
        v[0:3] += self.sigma_v * noise[6:9]
        return replace(state, q=q, v=v)


def _axis_angle(rotvec: np.ndarray) -> tuple[np.ndarray, float]:
    angle = float(np.linalg.norm(rotvec))
    if angle < 1e-15:
        return np.array([1.0, 0.0, 0.0]), 0.0
    return rotvec / angle, angle
