"""Out of the loop: the controller as a real-time process that talks to a robot over DDS.

Three commands (extra ``[runtime]``: ``cyclonedds``), one concept per module:

* :mod:`.messages` -- the low-level state and command IDL structs (``LowState``,
  ``LowCmd``; units in their docstrings) and the topics' QoS; :mod:`.modes` -- their mode
  and run-state codes;
* :mod:`.wire` -- the two messages' bytes on the wire, written into reused buffers and read
  through views, without the binding's per-field Python machinery;
* :mod:`.transport` -- a DDS participant with one reader and one writer, waits without
  threads, the raw-bytes take and write, and the check that refuses a second controller (or
  robot) on the same topic;
* :mod:`.clock` -- the monotonic clock, absolute-deadline pacing with a short spin before
  each tick, and the process set-up (scheduler, CPU, DDS threads, garbage collector);
  :mod:`.keeper` -- the optional SCHED_IDLE busy loop that keeps a pinned process's CPU
  from idling while it sleeps (``runtime.keep_awake``);
* :mod:`.motor` -- the simulated robot's motor model (PD + feed-forward, torque limits,
  latency of N ticks) and its watchdog (damping mode);
* :mod:`.codec` -- a world state to a ``LowState`` (joint sensors, IMU, foot forces) and
  back to a :class:`~anchorwbc.world.RobotState` (the simulation-only passthrough);
* :mod:`.metrics` -- fixed-memory latency histograms, per-phase step timers and the run's
  figures;
* :mod:`.robot` -- ``anchorwbc robot``: a world (any engine, through the
  :class:`~anchorwbc.world.World` protocol only) paced against the wall clock;
* :mod:`.scenario` -- the controller side of a walk or stand built from the first state
  message (no world);
* :mod:`.serve` -- ``anchorwbc serve``: estimator, planner and whole-body QP on the
  robot's state stream;
* :mod:`.results` -- the robot's and the controller's logs merged into one run log and
  the scenario's summary;
* :mod:`.loopback` -- ``anchorwbc loopback``: both processes, started, watched and
  stopped; :mod:`.bench` -- its figures in ``anchorwbc bench --loopback``;
* :mod:`.options` -- the ``runtime`` options (:class:`RuntimeConfig`) and
  :mod:`.extra` -- the check for the optional extra.

:mod:`.options`, :mod:`.extra`, :mod:`.modes`, :mod:`.wire`, :mod:`.codec`, :mod:`.motor`,
:mod:`.metrics`, :mod:`.clock` and :mod:`.keeper` import without cyclonedds; the others need it
(docs/runtime.md).
"""

from __future__ import annotations

from anchorwbc.runtime.extra import EXTRA_HINT, dds_missing
from anchorwbc.runtime.options import RuntimeConfig

__all__ = ["EXTRA_HINT", "RuntimeConfig", "dds_missing"]
