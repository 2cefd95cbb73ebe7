"""A controller written only against anchorwbc's documented controller protocol.

``SmoothedStandard`` runs anchorwbc's standard task-space QP (obtained by name from the
registry, never subclassed) and low-pass filters its joint torques with a first-order filter
of time constant ``smoothing_s``: τ ← τ_prev + (1 − exp(−Δt/T)) (τ_qp − τ_prev).  Its
options are its own section ``controllers.smoothed_standard`` of the configuration tree.

Install it next to anchorwbc (``pip install -e examples/my_controller``), then::

    anchorwbc walk --controller smoothed_standard --out out/smoothed
    anchorwbc config show walk --controller smoothed_standard
    anchorwbc campaign push --trials 4 --controllers smoothed_standard,standard --db s.sqlite
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, ClassVar

import numpy as np

from anchorwbc.controllers import (
    BaseController,
    ControllerConfig,
    ControlOutput,
    ControlReference,
    StandardConfig,
    make_controller,
)
from anchorwbc.model import NominalModel


@dataclass
class SmoothedConfig(ControllerConfig):
    """The options of ``smoothed_standard`` (its ``control_rate`` is inherited)."""

    smoothing_s: float = 0.002  # s, torque filter time constant
    kp: float = 100.0  # 1/s², the inner standard QP's CoM gain K_p of (22)
    kv: float = 10.0  # 1/s, its K_v

    def validate(self) -> None:
        if not self.smoothing_s >= 0.0:
            raise ValueError("smoothing_s must be non-negative")


class SmoothedStandard(BaseController):
    """Standard QP + first-order torque filter (see the module docstring)."""

    name = "smoothed_standard"
    config_class: ClassVar[type] = SmoothedConfig

    def __init__(self, model: NominalModel, config: SmoothedConfig) -> None:
        self.config = config
        self.model = model
        inner = StandardConfig(control_rate=config.control_rate, kp=config.kp, kv=config.kv)
        self._inner = make_controller("standard", model, inner)
        self.control_dt = self._inner.control_dt
        tau = config.smoothing_s
        self._blend = 1.0 if tau == 0.0 else 1.0 - math.exp(-self.control_dt / tau)
        self._tau = np.zeros(model.nu)

    def reset(self, q: np.ndarray, v: np.ndarray, t: float) -> None:
        self._inner.reset(q, v, t)
        self._tau = self.model.tau_g[6:].copy()  # gravity compensation at the start

    def step(self, q: np.ndarray, v: np.ndarray, t: float,
             ref: ControlReference) -> ControlOutput:
        out = self._inner.step(q, v, t, ref)
        self._tau = self._tau + self._blend * (out.tau - self._tau)
        log = {**out.log, "tau_qp_sq": float(out.tau @ out.tau)}
        return replace(out, tau=self._tau.copy(), log=log)

    def summary(self, log: dict[str, np.ndarray]) -> dict[str, Any]:
        """How much the filter changed the torques: ∫(τ_qpᵀτ_qp − τᵀτ) over the run [N² m² s]."""
        return {"filter_energy_change": float(np.sum(log["tau_qp_sq"] - log["tau_sq"])
                                              * self.control_dt)}

    def counters(self) -> dict[str, int]:
        return self._inner.counters()
