"""Constraints of the whole-body QP, one per file: (17) dynamics, (18) interface,
(19) contacts, (20) friction, (21) torque limits; and the passivity row of the ``passive``
controller (p_int ≤ 0, Corollary 1)."""

from anchorwbc.qp.constraints.contact import ContactConstraint
from anchorwbc.qp.constraints.dynamics import DynamicsConstraint
from anchorwbc.qp.constraints.friction import FrictionConstraint
from anchorwbc.qp.constraints.interface import (
    InterfaceConstraint,
    InterfaceTerms,
    nullspace_projector_t,
)
from anchorwbc.qp.constraints.passivity import PassivityConstraint, passivity_row
from anchorwbc.qp.constraints.torque_limits import TorqueLimits

__all__ = ["ContactConstraint", "DynamicsConstraint", "FrictionConstraint",
           "InterfaceConstraint", "InterfaceTerms", "PassivityConstraint", "TorqueLimits",
           "nullspace_projector_t", "passivity_row"]
