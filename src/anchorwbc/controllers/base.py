"""What every whole-body controller takes and returns, and the registry that names them."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from anchorwbc.model import NominalModel
from anchorwbc.qp.context import SwingTarget


@dataclass
class ControlReference:
    """References for one control step, from the planner (or a standing scenario).

    ``p_lip``, ``v_lip``, ``a_lip``: the LIP template's CoM state x3 and its acceleration
    (eq. 2) [m, m/s, m/s²]; ``stance``: feet in contact; ``swing``: swing-foot targets;
    ``load``: contact-blending weight per stance foot in [0, 1].
    """

    p_lip: np.ndarray
    v_lip: np.ndarray
    a_lip: np.ndarray
    stance: tuple[str, ...] = ("left", "right")
    swing: dict[str, SwingTarget] = field(default_factory=dict)
    load: dict[str, float] = field(default_factory=dict)
    torso_rot: np.ndarray = field(default_factory=lambda: np.eye(3))


@dataclass
class ControlOutput:
    """Result of one control step."""

    tau: np.ndarray  # (nu,) joint torques [N m]
    ok: bool  # the QP solved
    status: str
    solve_time_us: float
    fallback: bool  # tau is the fallback command, not a fresh QP solution
    forces: np.ndarray  # (3 * corners,) contact forces [N]
    qdd: np.ndarray  # (nv,) planned accelerations
    log: dict[str, float | np.ndarray] = field(default_factory=dict)


class Controller(Protocol):
    name: str
    model: NominalModel
    control_dt: float

    def reset(self, q: np.ndarray, v: np.ndarray, t: float) -> None: ...

    def step(self, q: np.ndarray, v: np.ndarray, t: float,
             ref: ControlReference) -> ControlOutput: ...


ControllerFactory = Callable[..., Controller]
_REGISTRY: dict[str, ControllerFactory] = {}


def register(name: str) -> Callable[[ControllerFactory], ControllerFactory]:
    """Class decorator adding a controller to the registry under ``name``."""

    def deco(factory: ControllerFactory) -> ControllerFactory:
        _REGISTRY[name] = factory
        return factory

    return deco


def controller_names() -> list[str]:
    return sorted(_REGISTRY)


def make_controller(name: str, model: NominalModel, **kwargs) -> Controller:
    """Instantiate a registered controller by name, e.g. ``"proposed"``."""
    if name not in _REGISTRY:
        raise ValueError(f"unknown controller {name!r}; registered: {controller_names()}")
    return _REGISTRY[name](model, **kwargs)
