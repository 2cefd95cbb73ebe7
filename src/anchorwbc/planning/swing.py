"""Swing-foot trajectories from the lift-off foothold to the touchdown foothold.

With T = t_touchdown − t_liftoff [s] and τ = (t − t_liftoff)/T ∈ [0, 1]:

* x, y and yaw follow the quintic minimum-jerk blend s(τ) = 10τ³ − 15τ⁴ + 6τ⁵, which has
  zero velocity and acceleration at both ends; yaw moves along the shorter way round.
* z is two quintic halves: from z₀ up to the apex z_a = max(z₀, z₁) + apex_height over
  τ ∈ [0, ½], then down to z₁ over τ ∈ [½, 1], each half with zero velocity and
  acceleration at its ends.  So z is C² (jerk jumps at the apex), rests at lift-off,
  apex and touchdown, peaks exactly at mid-swing, and never exceeds z_a.  (A single 6th
  order polynomial through the apex would overshoot z_a whenever z₀ ≠ z₁.)

Outside [t_liftoff, t_touchdown] the trajectory is clamped to its end poses at rest.
Positions are of the sole centre (the foothold point) [m]; yaw [rad].
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from anchorwbc.planning.footsteps import Step, wrap_angle

FloatArray = NDArray[np.float64]


def min_jerk(tau: float) -> tuple[float, float, float]:
    """(s, ds/dτ, d²s/dτ²) of the quintic 10τ³ − 15τ⁴ + 6τ⁵, τ clamped to [0, 1]."""
    x = min(max(tau, 0.0), 1.0)
    x2 = x * x
    s = x2 * x * (10.0 + x * (-15.0 + 6.0 * x))
    ds = 30.0 * x2 * (1.0 - x) ** 2
    dds = 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x)
    return s, ds, dds


class SwingSample(NamedTuple):
    """Desired swing-foot state: position (3,) [m], velocity (3,) [m/s], acceleration (3,)
    [m/s²], yaw [rad], yaw rate [rad/s], yaw acceleration [rad/s²]."""

    pos: FloatArray
    vel: FloatArray
    acc: FloatArray
    yaw: float
    yaw_rate: float
    yaw_acc: float


@dataclass(frozen=True, eq=False)
class SwingTrajectory:
    """Swing of one foot from (start, start_yaw) at t_liftoff to (end, end_yaw) at
    t_touchdown [s]; ``apex_height`` [m] above the higher end at mid-swing."""

    start: FloatArray
    end: FloatArray
    t_liftoff: float
    t_touchdown: float
    start_yaw: float = 0.0
    end_yaw: float = 0.0
    apex_height: float = 0.10
    # Per-sample constants as Python floats (derived in __post_init__; scalar arithmetic
    # on floats is much cheaper per call than NumPy on 3-vectors, and rounds identically).
    _start_xyz: tuple[float, float, float] = field(init=False, repr=False)
    _delta_xyz: tuple[float, float, float] = field(init=False, repr=False)  # end − start [m]
    _inv_duration: float = field(init=False, repr=False)  # 1/T [1/s]
    _delta_yaw: float = field(init=False, repr=False)  # shorter way round [rad]
    _end_z: float = field(init=False, repr=False)  # m
    _apex_z: float = field(init=False, repr=False)  # m

    def __post_init__(self) -> None:
        for name in ("start", "end"):
            arr = np.array(getattr(self, name), dtype=float).reshape(-1)
            if arr.shape != (3,):
                raise ValueError(f"swing {name} must be a 3-vector, got {getattr(self, name)}")
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        if not self.t_touchdown > self.t_liftoff:
            raise ValueError(
                f"swing duration must be positive: touchdown {self.t_touchdown} s <= "
                f"lift-off {self.t_liftoff} s"
            )
        if not self.apex_height >= 0.0:
            raise ValueError(f"apex_height must be >= 0, got {self.apex_height} m")
        object.__setattr__(self, "_start_xyz", tuple(self.start.tolist()))
        object.__setattr__(self, "_delta_xyz", tuple((self.end - self.start).tolist()))
        object.__setattr__(self, "_inv_duration", 1.0 / self.duration)
        object.__setattr__(self, "_delta_yaw", wrap_angle(self.end_yaw - self.start_yaw))
        object.__setattr__(self, "_end_z", float(self.end[2]))
        object.__setattr__(self, "_apex_z", self.apex_z)

    @classmethod
    def from_step(cls, step: Step, apex_height: float = 0.10,
                  start_position: ArrayLike | None = None,
                  start_yaw: float | None = None) -> SwingTrajectory:
        """Swing of a planned step (``step.start`` -> ``step.target``); the start pose may
        be overridden, e.g. by the foot's actual touchdown pose."""
        if step.start is None:
            raise ValueError("step has no start foothold: take steps from a FootstepPlan")
        pos = step.start.position if start_position is None else start_position
        yaw = step.start.yaw if start_yaw is None else start_yaw
        return cls(np.asarray(pos, dtype=float), step.target.position, step.t_liftoff,
                   step.t_touchdown, float(yaw), step.target.yaw, apex_height)

    @property
    def duration(self) -> float:
        return self.t_touchdown - self.t_liftoff

    @property
    def apex_z(self) -> float:
        """Height of the apex [m] (reached at mid-swing)."""
        return float(max(self.start[2], self.end[2]) + self.apex_height)

    def progress(self, t: float) -> float:
        """τ = (t − t_liftoff)/T clamped to [0, 1]."""
        return min(max((t - self.t_liftoff) / self.duration, 0.0), 1.0)

    def sample(self, t: float) -> SwingSample:
        """Desired pose, velocity and acceleration at time t [s] (clamped outside the
        swing)."""
        tau = self.progress(t)
        inv_t = self._inv_duration
        s, ds, dds = min_jerk(tau)
        x0, y0, _ = self._start_xyz
        dx, dy, _ = self._delta_xyz
        rate = ds * inv_t  # ds/dt [1/s]
        rate2 = dds * inv_t * inv_t  # d²s/dt² [1/s²]
        z, vz, az = self._height(tau, inv_t)
        dyaw = self._delta_yaw
        return SwingSample(np.array([x0 + dx * s, y0 + dy * s, z]),
                           np.array([dx * rate, dy * rate, vz]),
                           np.array([dx * rate2, dy * rate2, az]),
                           self.start_yaw + dyaw * s, dyaw * ds * inv_t,
                           dyaw * dds * inv_t * inv_t)

    def _height(self, tau: float, inv_t: float) -> tuple[float, float, float]:
        """(z, ż, z̈) of the two quintic halves."""
        z_apex = self._apex_z
        if tau <= 0.5:
            z_from, z_to, sigma = self._start_xyz[2], z_apex, 2.0 * tau
        else:
            z_from, z_to, sigma = z_apex, self._end_z, 2.0 * tau - 1.0
        s, ds, dds = min_jerk(sigma)
        dz = z_to - z_from
        rate = 2.0 * inv_t  # dσ/dt
        return z_from + dz * s, dz * ds * rate, dz * dds * rate * rate

