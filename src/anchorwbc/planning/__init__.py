"""Walking planner (pure NumPy/SciPy): footstep plans, the LIP CoM plan of Σ3 (eq. 2),
swing-foot trajectories and the gait phase machine.

Typical use::

    steps = straight_plan()                      # 8 steps of 0.5 m, 1.0 s single/double
    lip = plan_lip(steps, height=1.0)            # CoM plan by ZMP preview control
    gait = GaitSchedule(steps)
    p, v, a = lip.sample(t)                      # x3 reference for eq. (4)
    phase = gait.phase(t)                        # contacts, swing targets, load weights
"""

from anchorwbc.planning.footsteps import (
    SIDES,
    ContactPhase,
    FootGeometry,
    Foothold,
    FootstepPlan,
    Side,
    Step,
    StepLimits,
    convex_hull,
    curved_plan,
    load_plan,
    other_side,
    polygon_margin,
    save_plan,
    standing_plan,
    straight_plan,
)
from anchorwbc.planning.gait import GaitPhase, GaitSchedule, GaitSegment, TouchdownEvent
from anchorwbc.planning.lip_plan import (
    LipPlan,
    PreviewController,
    ZmpReference,
    plan_lip,
    zmp_margin,
    zmp_margins,
    zmp_reference,
)
from anchorwbc.planning.swing import SwingSample, SwingTrajectory, min_jerk

__all__ = [
    "SIDES",
    "ContactPhase",
    "FootGeometry",
    "Foothold",
    "FootstepPlan",
    "GaitPhase",
    "GaitSchedule",
    "GaitSegment",
    "LipPlan",
    "PreviewController",
    "Side",
    "Step",
    "StepLimits",
    "SwingSample",
    "SwingTrajectory",
    "TouchdownEvent",
    "ZmpReference",
    "convex_hull",
    "curved_plan",
    "load_plan",
    "min_jerk",
    "other_side",
    "plan_lip",
    "polygon_margin",
    "save_plan",
    "standing_plan",
    "straight_plan",
    "zmp_margin",
    "zmp_margins",
    "zmp_reference",
]
