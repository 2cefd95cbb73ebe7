"""Footstep plans: where and when each foot is on the ground.

Conventions
-----------
World frame: z up, x forward; feet are ``"left"`` (at +y when standing) and ``"right"``.
A *foothold* is the pose of the sole centre (the centre of the bottom face of the sole box)
on the ground: position (x, y, z) [m] and yaw [rad].  The sole rectangle (the support
polygon of one foot, :class:`FootGeometry`) is centred on the foothold, ``length`` along the
foot's x axis and ``width`` along its y axis.

Times [s]: the plan runs over [t_start, t_end].  Both feet stand on their initial footholds
at t_start.  Step k swings foot ``side`` over the half-open interval
[t_liftoff, t_touchdown): the foot is in contact for t < t_liftoff and again from
t_touchdown on (on the step's target foothold).  Before t_start and after t_end the
contact state of t_start / t_end is held.  Double-support durations (t_start to the first
lift-off, each touchdown to the next lift-off, the last touchdown to t_end) must be
positive, and the swing sides alternate.

Step length (generators :func:`straight_plan`, :func:`curved_plan`) follows Kurtz's
``valkyrie_drake`` walking pattern generator: ``step_length`` is the distance a swinging
foot travels in a full step, so in steady walking one foot lands ``step_length / 2`` ahead
of the other.  The first step is a half step (the swing foot lands ``step_length / 2``
ahead of the stance foot) and the last step brings the feet together side by side; both
travel ``step_length / 2``.  ``n_steps`` counts all steps including these two.

JSON schema (:func:`save_plan` / :func:`load_plan`, :meth:`FootstepPlan.to_dict`)
-----------------------------------------------------------------------------------
::

    {
      "format": "anchorwbc.footstep_plan",
      "version": 1,
      "t_start": 0.0,                       # s
      "t_end": 19.0,                        # s, end of the final double support
      "geometry": {"length": 0.27, "width": 0.16},               # m (optional)
      "limits": {"max_step_length": 1.0, "min_clearance": 0.02},  # m (optional)
      "initial": {
        "left":  {"position": [0.0,  0.138, 0.0], "yaw": 0.0},   # m, rad
        "right": {"position": [0.0, -0.138, 0.0], "yaw": 0.0}
      },
      "steps": [                            # in time order, alternating sides
        {"side": "right", "t_liftoff": 1.0, "t_touchdown": 2.0,
         "position": [0.25, -0.138, 0.0], "yaw": 0.0},
        ...
      ]
    }

The implementation is split by concept: :mod:`~anchorwbc.planning.foot_geometry`
(sole rectangle, step limits, polygons), :mod:`~anchorwbc.planning.footstep_plan`
(plan data types and validation), :mod:`~anchorwbc.planning.plan_json` (JSON
serialisation and plan files) and :mod:`~anchorwbc.planning.plan_generators` (straight,
curved and standing plans); every name stays importable from this module.
"""

from anchorwbc.constants import SIDES, Side
from anchorwbc.planning.foot_geometry import (
    FloatArray,
    FootGeometry,
    StepLimits,
    convex_hull,
    other_side,
    polygon_margin,
    rotation_2d,
    wrap_angle,
)
from anchorwbc.planning.footstep_plan import ContactPhase, Foothold, FootstepPlan, Step
from anchorwbc.planning.plan_generators import curved_plan, standing_plan, straight_plan
from anchorwbc.planning.plan_json import FORMAT_NAME, FORMAT_VERSION, load_plan, save_plan

__all__ = [
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "SIDES",
    "ContactPhase",
    "FloatArray",
    "FootGeometry",
    "Foothold",
    "FootstepPlan",
    "Side",
    "Step",
    "StepLimits",
    "convex_hull",
    "curved_plan",
    "load_plan",
    "other_side",
    "polygon_margin",
    "rotation_2d",
    "save_plan",
    "standing_plan",
    "straight_plan",
    "wrap_angle",
]
