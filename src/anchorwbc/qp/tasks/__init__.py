"""Weighted lower-priority tasks of the whole-body QP, one per file."""

from anchorwbc.qp.tasks.angular_momentum import AngularMomentumTask
from anchorwbc.qp.tasks.com_acceleration import ComAccelerationTask
from anchorwbc.qp.tasks.com_input import ComInputTask
from anchorwbc.qp.tasks.orientation import TorsoOrientationTask, rotation_error
from anchorwbc.qp.tasks.posture import PostureTask
from anchorwbc.qp.tasks.regularization import Regularization
from anchorwbc.qp.tasks.slack_penalty import SlackPenalty
from anchorwbc.qp.tasks.swing_foot import SwingFootTask

__all__ = ["AngularMomentumTask", "ComAccelerationTask", "ComInputTask", "PostureTask",
           "Regularization", "SlackPenalty", "SwingFootTask", "TorsoOrientationTask",
           "rotation_error"]
