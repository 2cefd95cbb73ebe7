"""Machinery shared by the QP-based whole-body controllers (proposed and standard).

A :class:`WholeBodyController` keeps one :class:`~anchorwbc.qp.problem.WholeBodyQP` per
contact structure (built on first use, refilled in place every step), solves it with the
configured solver, and applies the documented fallback on a failed solve: the last
successful torques are held and the failure is counted; after ``max_failures``
consecutive failures the output is marked not ok.  Subclasses choose the layout, the
constraint blocks and tasks, and what is logged.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from anchorwbc import kernels
from anchorwbc.controllers.base import (
    BaseController,
    ControllerConfig,
    ControlOutput,
    ControlReference,
)
from anchorwbc.model import NominalModel
from anchorwbc.qp.active_set import ActiveSetWarmStart
from anchorwbc.qp.constraints import (
    ContactConstraint,
    DynamicsConstraint,
    FrictionConstraint,
    InterfaceTerms,
    TorqueLimits,
)
from anchorwbc.qp.context import QPContext, StepTargets
from anchorwbc.qp.layout import VariableLayout
from anchorwbc.qp.problem import WholeBodyQP
from anchorwbc.qp.solver import QPResult, make_solver
from anchorwbc.qp.tasks import (
    AngularMomentumTask,
    PostureTask,
    Regularization,
    SwingFootTask,
    TorsoOrientationTask,
)
from anchorwbc.types import NonNegative, NonNegativeInt, Positive, UnitInterval


@dataclass
class TaskWeights:
    """Weights and gains of the lower-priority tasks: identical for every controller."""

    swing: SwingFootTask = field(default_factory=SwingFootTask)
    torso: TorsoOrientationTask = field(default_factory=TorsoOrientationTask)
    angular_momentum: AngularMomentumTask = field(default_factory=AngularMomentumTask)
    posture: PostureTask = field(default_factory=PostureTask)
    reg_qdd: NonNegative = 1e-4
    reg_tau: NonNegative = 0.0  # τ is fixed by v̇ and f through (17); v̇ and f are regularised
    reg_f: NonNegative = 1e-5

    def tasks(self) -> list:
        return [self.swing, self.torso, self.angular_momentum, self.posture,
                Regularization("qdd", self.reg_qdd), Regularization("tau", self.reg_tau),
                Regularization("f", self.reg_f)]


@dataclass
class WbcConfig(ControllerConfig):
    """Parameters common to all QP whole-body controllers (section ``controllers.<name>``
    of the configuration tree; ranges are checked when a tree is resolved)."""

    solver: Literal["daqp", "proxqp"] = "daqp"
    mu: Positive = 0.7  # friction coefficient assumed by the controller (pyramid inscribed)
    fz_min: NonNegative = 0.0  # N per sole corner
    torque_scale: UnitInterval = 1.0  # fraction of the motors' torque limits used
    max_failures: NonNegativeInt = 20  # consecutive failed solves before giving up
    eliminate_tau: bool = True  # τ from the actuated rows of (17) instead of a variable
    warm_start: bool = True  # verified active-set warm start (anchorwbc.qp.active_set)
    weights: TaskWeights = field(default_factory=TaskWeights)

    def validate(self) -> None:
        if not self.control_rate > 0:
            raise ValueError("control_rate must be positive")
        if not self.mu > 0:
            raise ValueError("mu must be positive")
        if not 0 < self.torque_scale <= 1.0:
            raise ValueError("torque_scale must be in (0, 1]")


class WholeBodyController(BaseController):
    """Base class: QP per contact structure, solve, fallback (see module docstring)."""

    name = "wbc"

    def __init__(self, model: NominalModel, config: WbcConfig) -> None:
        config.validate()
        self.config = config
        self.model = model
        self.control_dt = 1.0 / config.control_rate
        self.solver = ActiveSetWarmStart(make_solver(config.solver), enabled=config.warm_start)
        self._qps: dict[tuple[str, ...], WholeBodyQP] = {}
        self._last_tau = np.zeros(model.nu)
        self.failures = 0
        self.consecutive_failures = 0
        # wall-clock split of the last step [µs]: model terms, QP assembly (incl. the
        # subclass's preparation), solve, and the whole step
        self.timing = {"model_us": 0.0, "assembly_us": 0.0, "solve_us": 0.0, "step_us": 0.0}

    # -- hooks for subclasses -------------------------------------------------------------
    def layout(self, stance: tuple[str, ...]) -> VariableLayout:
        raise NotImplementedError

    def extra_constraints(self) -> list:
        """Equality/inequality blocks besides dynamics, contacts and friction."""
        return []

    def extra_bounds(self) -> list:
        """Variable-bound blocks besides the torque limits and friction (e.g. a slack ≥ 0)."""
        return []

    def primary_tasks(self) -> list:
        return []

    def prepare(self, ref: ControlReference) -> tuple[StepTargets, InterfaceTerms | None]:
        """The controller's targets and the interface (8)'s terms (None without (18)) for
        this step (model already updated); the QP reads ``ref`` itself for the rest."""
        raise NotImplementedError

    def finish(self, ctx: QPContext, x: np.ndarray, result: QPResult) -> dict:
        """Post-solve bookkeeping; returns the step's log entries."""
        return {}

    def counters(self) -> dict[str, int]:
        """The warm-started solver's counts (warm hits, corrected, cold, skipped, and
        refined: accepted after one refinement step, counted among the first two)."""
        return {"warm_hits": self.solver.warm_hits, "corrected": self.solver.corrected,
                "cold_solves": self.solver.cold_solves, "skipped": self.solver.skipped,
                "refined": self.solver.refined}

    # -- shared ---------------------------------------------------------------------------
    def qp_for(self, stance: tuple[str, ...]) -> WholeBodyQP:
        """The QP of one contact structure, built on first use and reused after."""
        if stance not in self._qps:
            friction = FrictionConstraint(self.config.mu, self.config.fz_min)
            limits = TorqueLimits(self.config.torque_scale)
            layout = self.layout(stance)
            self._qps[stance] = WholeBodyQP(
                layout,
                [DynamicsConstraint(), *self.extra_constraints(), ContactConstraint(),
                 friction, limits],
                [limits, friction, *self.extra_bounds()],
                [*self.primary_tasks(), *self.config.weights.tasks(),
                 *self._strict_convexity(layout)],
            )
        return self._qps[stance]

    def _strict_convexity(self, layout: VariableLayout) -> list:
        """With τ a decision variable and no τ cost, a 1e-12 Tikhonov term keeps H ≻ 0
        (τ is fixed by (17) anyway; measured: the torques move by < 2e-7 relative)."""
        if layout.with_tau and self.config.weights.reg_tau == 0.0:
            return [Regularization("tau", 1e-12)]
        return []

    def reset(self, q: np.ndarray, v: np.ndarray, t: float = 0.0) -> None:
        self.model.update(q, v)
        self._last_tau = self.model.tau_g[6:].copy()
        self.failures = 0
        self.consecutive_failures = 0

    def step(self, q: np.ndarray, v: np.ndarray, t: float,
             ref: ControlReference) -> ControlOutput:
        try:
            return self._step(q, v, t, ref)
        except SystemError as exc:  # Ctrl-C inside a numba kernel arrives wrapped
            raise kernels.unwrap_interrupt(exc) from exc

    def _step(self, q: np.ndarray, v: np.ndarray, t: float,
              ref: ControlReference) -> ControlOutput:
        t0 = time.perf_counter()
        self.model.update(q, v)
        t1 = time.perf_counter()
        targets, interface = self.prepare(ref)
        qp = self.qp_for(ref.stance)
        ctx = QPContext(self.model, qp.layout, ref, targets, interface)
        problem = qp.assemble(ctx)
        t2 = time.perf_counter()
        result = self.solver.solve(problem)
        t3 = time.perf_counter()
        lay = qp.layout
        if result.ok:
            x = result.x
            tau = qp.torques(ctx, x)
            self._last_tau = tau
            self.consecutive_failures = 0
        else:
            x = np.zeros(lay.n)
            tau = self._last_tau.copy()
            self.failures += 1
            self.consecutive_failures += 1
        log = self.finish(ctx, x, result)
        log.setdefault("tau_sq", float(tau.dot(tau)))
        t4 = time.perf_counter()
        self.timing.update(model_us=(t1 - t0) * 1e6, assembly_us=(t2 - t1) * 1e6,
                           solve_us=(t3 - t2) * 1e6, step_us=(t4 - t0) * 1e6)
        return ControlOutput(
            tau=tau, ok=result.ok or self.consecutive_failures <= self.config.max_failures,
            status=result.status, solve_time_us=result.solve_time_us,
            fallback=not result.ok, forces=x[lay.f], qdd=x[lay.qdd], log=log,  # x is this step's
        )
