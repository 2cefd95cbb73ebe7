"""The "standard" task-space QP baseline (paper eq. 22).

Same tasks, constraints (17), (19), (20), (21), solver and weights as the proposed
controller, but no interface constraint (18) and no u2: the LIP is tracked through a desired
CoM acceleration as a cost,

    ẍ_com^des = a_lip + K_v (v_lip − ẋ_com) + K_p (p_lip − x_com),               (22)

    w_com ‖ẍ_com − ẍ_com^des‖²  with  m ẍ_com = Σ_j f_cj + m g  (Newton, exact).

(The paper's (22) names the velocity gain K_P^lip and the position gain K_D^lip; we call them
by what they multiply.)  The gains are tuned so that the CoM step response matches the
proposed controller's (``scripts/tune_standard.py``, result in docs/tuning.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from anchorwbc import kernels
from anchorwbc.controllers.base import ControlReference, register
from anchorwbc.controllers.wbc import WbcConfig, WholeBodyController
from anchorwbc.kernels import com_terms as _com_kernels
from anchorwbc.model import GRAVITY, NominalModel
from anchorwbc.qp.context import QPContext, StepTargets
from anchorwbc.qp.layout import VariableLayout
from anchorwbc.qp.solver import QPResult
from anchorwbc.qp.tasks.com_acceleration import ComAccelerationTask
from anchorwbc.types import NonNegative, Positive


@dataclass
class StandardConfig(WbcConfig):
    """Parameters of the standard controller (22): its own gains, the shared rest."""

    kp: Positive = 100.0  # K_p of (22) [1/s^2]
    kv: Positive = 10.0  # K_v of (22) [1/s]
    com_weight: NonNegative = 1e3  # w_com [(m/s^2)^-2]

    def validate(self) -> None:
        super().validate()
        if self.kp <= 0 or self.kv <= 0:
            raise ValueError("kp and kv of (22) must be positive")


@register("standard")
class StandardController(WholeBodyController):
    """Task-space inverse-dynamics QP tracking the LIP by a CoM-acceleration cost (22)."""

    name = "standard"
    config_class = StandardConfig
    config: StandardConfig

    def __init__(self, model: NominalModel, config: StandardConfig | None = None) -> None:
        super().__init__(model, config or StandardConfig())
        # (22) and Newton's ẍ_com by one kernel call each (the same bits as the NumPy form)
        self._compiled = kernels.ENABLED

    def layout(self, stance: tuple[str, ...]) -> VariableLayout:
        return VariableLayout(self.model.nv, self.model.nu, stance, with_u2=False,
                              with_tau=not self.config.eliminate_tau,
                              points_per_foot=self.model.points_per_foot)

    def primary_tasks(self) -> list:
        return [ComAccelerationTask(self.config.com_weight)]

    def prepare(self, ref: ControlReference) -> tuple[StepTargets, None]:
        """ẍ_des of (22) at this step's CoM state."""
        model, config = self.model, self.config
        com, vel = model.com, model.com_vel
        acc = None
        if self._compiled:
            asarray = np.asarray
            a_lip = asarray(ref.a_lip, dtype=float)
            v_lip, p_lip = asarray(ref.v_lip, dtype=float), asarray(ref.p_lip, dtype=float)
            acc = np.empty(3)
            if not (a_lip.ndim == v_lip.ndim == p_lip.ndim == 1 and _com_kernels.com_acc_des(
                    a_lip, v_lip, p_lip, vel, com, config.kv, config.kp, acc)):
                acc = None  # not three 3-vectors: the NumPy form's error
        if acc is None:
            acc = ref.a_lip + config.kv * (ref.v_lip - vel) + config.kp * (ref.p_lip - com)
        self._acc_des = acc
        return StepTargets(com_acc_des=acc), None

    def finish(self, ctx: QPContext, x: np.ndarray, result: QPResult) -> dict:
        """The estimated CoM, ẍ_des and the solution's ẍ_com = Σ f / m − g (Newton)."""
        model = self.model
        if self._compiled:
            acc = np.empty(3)
            _com_kernels.com_acceleration(x[ctx.layout.f], model.mass, GRAVITY, acc)
        else:
            forces = x[ctx.layout.f].reshape(-1, 3)
            acc = forces.sum(axis=0) / model.mass - np.array([0.0, 0.0, GRAVITY])
        return {"y1_est": model.com.copy(), "com_acc_des": self._acc_des, "com_acc": acc}
