"""Whole-body controllers, chosen by name from one registry (``make_controller``)."""

from anchorwbc.controllers.base import (
    BaseController,
    Controller,
    ControllerConfig,
    ControlOutput,
    ControlReference,
    config_class,
    controller_names,
    make_controller,
    register,
)
from anchorwbc.controllers.proposed import ProposedConfig, ProposedController
from anchorwbc.controllers.standard import StandardConfig, StandardController
from anchorwbc.controllers.wbc import TaskWeights, WbcConfig, WholeBodyController

__all__ = ["BaseController", "ControlOutput", "ControlReference", "Controller",
           "ControllerConfig", "ProposedConfig", "ProposedController", "StandardConfig",
           "StandardController", "TaskWeights", "WbcConfig", "WholeBodyController",
           "config_class", "controller_names", "make_controller", "register"]
