"""The simulated robot's motors and their watchdog.

:class:`MotorModel` -- per joint, τ = kp (q_des − q) + kd (dq_des − dq) + τ_ff [N m], clipped
to the joint's torque limit, evaluated every world tick (as a motor driver does, faster than
the command stream).  With ``latency_ticks`` = N, a tick uses the newest command that had
arrived N ticks earlier.  In damping mode the command is replaced by kp = 0, kd =
``damping_kd`` [N m s/rad], τ_ff = 0: τ = −kd dq.  With kp = kd = 0 (the whole-body
controllers' torque commands) τ is τ_ff exactly, bit for bit.

:class:`Watchdog` -- armed by the first command; when no *fresh* command (a new sequence
number) has arrived for ``timeout`` it trips: damping mode, logged with the robot time and
how long the commands had been silent.  Damping holds until the robot restarts, unless
``recover`` (then the next fresh command leaves it).  The silence is measured on two
clocks, the wall clock and the robot's own (the simulated time: world ticks × the
timestep), and by default (``clock="both"``) the watchdog trips only when the commands have
been silent for longer than the timeout on both.  Each clock alone would charge the
controller with a stall of the *robot's* process: after a stall of more than a few ticks
the robot's pacer re-anchors (its clock stopped meanwhile, and it published no state, so
the controller had nothing to answer), which only the wall clock counts; after a shorter
one it runs the missed ticks back to back, so its clock races ahead of the controller's
answers, which only the robot's clock counts.  A controller that stalls while the robot
ticks on time is silent on both clocks alike and trips the watchdog.  ``clock="wall"`` or
``"robot"`` decides on that clock alone.

Neither allocates per tick: the command in use is copied into fixed arrays when it changes,
and the torque is computed in place.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal, get_args

import numpy as np

from anchorwbc.runtime.modes import CMD_DAMPING

Command = Any  # a LowCmd, or its wire form (anchorwbc.runtime.wire.WireCommand)


class MotorModel:
    """PD + feed-forward motors with torque limits ``limits`` [N m] (module docstring)."""

    def __init__(self, limits: np.ndarray, damping_kd: float, latency_ticks: int = 0) -> None:
        self.limits = np.asarray(limits, dtype=float).copy()
        n = self.n = len(self.limits)
        self.damping_kd = float(damping_kd)
        self.q_des, self.dq_des = np.zeros(n), np.zeros(n)
        self.kp, self.kd, self.tau_ff = np.zeros(n), np.zeros(n), np.zeros(n)
        self.tau = np.zeros(n)  # the last tick's output [N m]
        self._e, self._ed = np.zeros(n), np.zeros(n)
        self._delay: list[Command | None] = [None] * (int(latency_ticks) + 1)
        self._tick = 0
        self.command: Command | None = None  # the command in use

    def push(self, newest: Command | None) -> Command | None:
        """Start a tick whose newest received command is ``newest``; returns the command
        the tick uses (``latency_ticks`` old; None before the first one)."""
        delay = self._delay
        k = self._tick % len(delay)
        delay[k] = newest
        self._tick += 1
        used = delay[(k + 1) % len(delay)] if len(delay) > 1 else newest
        if used is not None and used is not self.command:
            self._load(used)
        return self.command

    def _load(self, cmd: Command) -> None:
        self.command = cmd
        if cmd.mode == CMD_DAMPING:  # the controller itself asks for damping
            self.q_des[:] = 0.0
            self.dq_des[:] = 0.0
            self.kp[:] = 0.0
            self.kd[:] = self.damping_kd
            self.tau_ff[:] = 0.0
            return
        self.q_des[:] = cmd.q_des
        self.dq_des[:] = cmd.dq_des
        self.kp[:] = cmd.kp
        self.kd[:] = cmd.kd
        self.tau_ff[:] = cmd.tau_ff

    def torque(self, q: np.ndarray, dq: np.ndarray, damping: bool) -> np.ndarray:
        """The motors' torques [N m] at joint angles ``q`` [rad] and rates ``dq`` [rad/s]
        (``damping``: the watchdog's damping mode).  A view, valid until the next call."""
        tau, e, ed = self.tau, self._e, self._ed
        if damping or self.command is None:
            np.multiply(dq, -self.damping_kd, out=tau)
        else:
            np.subtract(self.q_des, q, out=e)
            np.multiply(self.kp, e, out=e)
            np.subtract(self.dq_des, dq, out=ed)
            np.multiply(self.kd, ed, out=ed)
            np.add(e, ed, out=tau)
            np.add(tau, self.tau_ff, out=tau)
        np.clip(tau, -self.limits, self.limits, out=tau)
        return tau


@dataclass
class Trip:
    """One watchdog trip: robot time [s], how long commands had been silent [s] as the
    watchdog decides it, on the wall clock and on the robot's clock, and how late [s] the
    robot's own tick that saw it started (a stall of the robot's process: no state was
    published meanwhile, so the controller had nothing to answer)."""

    robot_time: float
    silence_s: float
    robot_late_s: float = 0.0  # how late the robot's own tick was (its process stalled)
    wall_silence_s: float = 0.0
    robot_silence_s: float = 0.0


WatchdogClock = Literal["both", "robot", "wall"]


class Watchdog:
    """Damping mode after ``timeout_ns`` without a fresh command, measured on ``clock``
    (module docstring)."""

    def __init__(self, timeout_ns: int, recover: bool = False,
                 clock: WatchdogClock = "both") -> None:
        if clock not in get_args(WatchdogClock):
            raise ValueError(f"watchdog clock must be one of {get_args(WatchdogClock)}, got "
                             f"{clock!r}")
        self.timeout_ns, self.recover = int(timeout_ns), bool(recover)
        self.clock = clock
        self.armed = False
        self.damping = False
        self.last_fresh_wall_ns = 0
        self.last_fresh_robot_ns = 0
        self.trips: list[Trip] = []
        self.recoveries = 0
        self.excused = 0  # silences over the timeout on one clock only that ended untripped
        self._excused_now = False

    def fresh(self, wall_ns: int, robot_ns: int) -> None:
        """A command with a new sequence number arrived at wall time ``wall_ns`` [ns], robot
        time ``robot_ns`` [ns]."""
        self.armed = True
        self.last_fresh_wall_ns, self.last_fresh_robot_ns = wall_ns, robot_ns
        if self._excused_now:  # a silence over the timeout on one clock only, now over
            self.excused += 1
        self._excused_now = False
        if self.damping and self.recover:
            self.damping = False
            self.recoveries += 1

    def check(self, wall_ns: int, robot_ns: int, robot_time: float, late_ns: int = 0) -> bool:
        """Whether the motors are in damping mode at this tick (wall time ``wall_ns``, robot
        time ``robot_ns`` [ns]; ``robot_time`` [s] is logged with a trip): it trips if the
        commands have been silent for longer than the timeout on the watchdog's clock.
        ``late_ns``: how late the tick checking it started, noted with a trip."""
        if self.armed and not self.damping:
            wall = wall_ns - self.last_fresh_wall_ns
            robot = robot_ns - self.last_fresh_robot_ns
            clock = self.clock
            silence = min(wall, robot) if clock == "both" else robot if clock == "robot" else wall
            if max(wall, robot) > self.timeout_ns >= silence:
                self._excused_now = True  # counted when the silence ends without a trip
            if silence > self.timeout_ns:
                self.damping = True
                self._excused_now = False
                self.trips.append(Trip(robot_time, silence * 1e-9, late_ns * 1e-9, wall * 1e-9,
                                       robot * 1e-9))
        return self.damping
