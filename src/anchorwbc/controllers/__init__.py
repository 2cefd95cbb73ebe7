"""Whole-body controllers, chosen by name from one registry."""

from anchorwbc.controllers.base import (
    ControlOutput,
    ControlReference,
    controller_names,
    make_controller,
    register,
)
from anchorwbc.controllers.proposed import ProposedConfig, ProposedController, TaskWeights

__all__ = ["ControlOutput", "ControlReference", "ProposedConfig", "ProposedController",
           "TaskWeights", "controller_names", "make_controller", "register"]
