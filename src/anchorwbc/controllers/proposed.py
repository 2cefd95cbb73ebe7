"""The proposed approximate-simulation whole-body controller (paper Section III-C).

Each control step (default 200 Hz):

1. the nominal model is updated at the estimated state (q, v);
2. u2_des = v_lip + K (x2 − p_lip) by the LIP interface (4);
3. the QP (15)-(21) is assembled for the current contact structure and solved: u2 is a
   decision variable, and (18) ties the whole-body input to the energy-shaping interface
   u_V(x1, x2, u2) of eq. (8) up to null-space torques;
4. the CoM model Σ2 (3) is integrated with the *optimised* u2: x2 ← x2 + Δt u2;
5. the certificates (9), (10), (12), (13) are logged.

Fallback on a failed solve: the last successful torques are held (the failure is counted
and reported).  After ``max_failures`` consecutive failures the output is marked failed
(``ok=False``) and the torque is still the held command; a fall detector decides what that
means for the run.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from anchorwbc import certificates as cert
from anchorwbc.controllers.base import ControlOutput, ControlReference, register
from anchorwbc.interfaces import EnergyShapingInterface, check_hurwitz, lip_interface
from anchorwbc.model import NominalModel
from anchorwbc.qp.constraints import (
    ContactConstraint,
    DynamicsConstraint,
    FrictionConstraint,
    InterfaceConstraint,
    TorqueLimits,
    nullspace_projector_t,
)
from anchorwbc.qp.context import QPContext, StepReferences
from anchorwbc.qp.layout import VariableLayout
from anchorwbc.qp.problem import WholeBodyQP
from anchorwbc.qp.solver import make_solver
from anchorwbc.qp.tasks import (
    AngularMomentumTask,
    ComInputTask,
    PostureTask,
    Regularization,
    SwingFootTask,
    TorsoOrientationTask,
)
from anchorwbc.templates import ComIntegrator


@dataclass
class TaskWeights:
    """Weights and gains of the lower-priority tasks, shared with the standard baseline."""

    com_input: float = 1e6  # w1 of (15) [(m/s)^-2]
    swing: SwingFootTask = field(default_factory=SwingFootTask)
    torso: TorsoOrientationTask = field(default_factory=TorsoOrientationTask)
    angular_momentum: AngularMomentumTask = field(default_factory=AngularMomentumTask)
    posture: PostureTask = field(default_factory=PostureTask)
    reg_qdd: float = 1e-4
    reg_tau: float = 1e-5
    reg_f: float = 1e-5
    reg_tau0: float = 1e-8


@dataclass
class ProposedConfig:
    """Parameters of the proposed controller; defaults from the paper where it gives them."""

    kappa: float = 5000.0  # κ of (8)
    kd: float = 1000.0  # K_D = kd I of (8)
    lip_gain: float = -15.0  # K = lip_gain I of (4), must be negative (Hurwitz)
    control_rate: float = 200.0  # Hz
    solver: str = "daqp"
    formulation: str = "reduced"  # "reduced" (3 rows of 18) or "full" (36 rows with τ0)
    mu: float = 0.7  # friction coefficient assumed by the controller (pyramid inscribed)
    fz_min: float = 0.0  # N per sole corner
    torque_scale: float = 1.0
    alpha_fraction: float = 0.5  # α = alpha_fraction × its upper bound at the first state
    max_failures: int = 20
    weights: TaskWeights = field(default_factory=TaskWeights)

    def validate(self) -> None:
        if self.kappa <= 0 or self.kd <= 0:
            raise ValueError("kappa and kd must be positive (Theorem 1)")
        if self.control_rate <= 0:
            raise ValueError("control_rate must be positive")
        if self.formulation not in ("reduced", "full"):
            raise ValueError("formulation must be 'reduced' or 'full'")
        if not 0.0 < self.alpha_fraction < 1.0:
            raise ValueError("alpha_fraction must be in (0, 1)")
        check_hurwitz(self.lip_gain * np.eye(3))


@register("proposed")
class ProposedController:
    """Approximate-simulation whole-body QP (15)-(21) with the interface constraint (18)."""

    name = "proposed"

    def __init__(self, model: NominalModel, config: ProposedConfig | None = None) -> None:
        self.config = config or ProposedConfig()
        self.config.validate()
        self.model = model
        self.control_dt = 1.0 / self.config.control_rate
        self.interface = EnergyShapingInterface(self.config.kappa, self.config.kd)
        self.kd = self.interface.kd_diag(model.nv)
        self.gain = self.config.lip_gain * np.eye(3)
        self.solver = make_solver(self.config.solver)
        self.com_model = ComIntegrator()
        self._qps: dict[tuple[str, ...], WholeBodyQP] = {}
        self._last_tau = np.zeros(model.nu)
        self.failures = 0
        self.consecutive_failures = 0
        self.alpha = 0.0
        self.alpha_bounds: cert.AlphaBounds | None = None

    # -- QP structure -------------------------------------------------------------------
    def _tasks(self) -> list:
        w = self.config.weights
        full = self.config.formulation == "full"
        tasks = [ComInputTask(w.com_input), w.swing, w.torso, w.angular_momentum, w.posture,
                 Regularization("qdd", w.reg_qdd), Regularization("tau", w.reg_tau),
                 Regularization("f", w.reg_f)]
        if full:
            tasks.append(Regularization("tau0", w.reg_tau0))
        return tasks

    def qp_for(self, stance: tuple[str, ...]) -> WholeBodyQP:
        """The QP of one contact structure, built on first use and reused after."""
        if stance not in self._qps:
            full = self.config.formulation == "full"
            layout = VariableLayout(self.model.nv, self.model.nu, stance, with_tau0=full)
            friction = FrictionConstraint(self.config.mu, self.config.fz_min)
            self._qps[stance] = WholeBodyQP(
                layout,
                [DynamicsConstraint(), InterfaceConstraint(full=full), ContactConstraint(),
                 friction],
                [TorqueLimits(self.config.torque_scale), friction],
                self._tasks(),
            )
        return self._qps[stance]

    # -- run ----------------------------------------------------------------------------
    def reset(self, q: np.ndarray, v: np.ndarray, t: float = 0.0) -> None:
        """Start a run: x2 at the (estimated) CoM, α fixed at this configuration."""
        self.model.update(q, v)
        self.com_model = ComIntegrator(self.model.com.copy())
        self.alpha_bounds = cert.alpha_bounds(self.config.kappa, self.kd, self.model.mass,
                                              self.model.M, self.model.J)
        self.alpha = self.config.alpha_fraction * self.alpha_bounds.upper
        self._last_tau = self.model.tau_g[6:].copy()
        self.failures = 0
        self.consecutive_failures = 0

    def step(self, q: np.ndarray, v: np.ndarray, t: float,
             ref: ControlReference) -> ControlOutput:
        model = self.model
        model.update(q, v)
        x2 = self.com_model.x2
        e = model.com - x2
        u2_des = lip_interface(x2, ref.p_lip, ref.v_lip, self.gain)
        uv_a, uv_b = self.interface.affine(model.tau_g, model.J, e, v)
        jbar = model.solve_M(model.J.T)  # M^-1 J^T (nv, 3)
        lam = np.linalg.inv(model.J @ jbar)
        jbar = jbar @ lam  # J̄ = M^-1 J^T Λ
        refs = StepReferences(stance=ref.stance, u2_des=u2_des, torso_rot=ref.torso_rot,
                              swing=ref.swing, load=ref.load)
        qp = self.qp_for(ref.stance)
        ctx = QPContext(model, qp.layout, refs, uv_a=uv_a, uv_B=uv_b, jbar_t=jbar.T)
        result = self.solver.solve(qp.assemble(ctx))
        lay = qp.layout
        if result.ok:
            x = result.x
            tau = x[lay.tau].copy()
            u2 = x[lay.u2].copy()
            self._last_tau = tau
            self.consecutive_failures = 0
        else:
            x = np.zeros(lay.n)
            tau = self._last_tau.copy()
            u2 = u2_des
            self.failures += 1
            self.consecutive_failures += 1
        self.com_model.step(u2, self.control_dt)
        log = self._certificates(ctx, e, u2, u2_des, tau, x, jbar, lam)
        log.update(alpha=self.alpha, x2=x2.copy(), u2_des=u2_des)
        return ControlOutput(
            tau=tau, ok=result.ok or self.consecutive_failures <= self.config.max_failures,
            status=result.status, solve_time_us=result.solve_time_us,
            fallback=not result.ok, forces=x[lay.f].copy(), qdd=x[lay.qdd].copy(), log=log,
        )

    def _certificates(self, ctx: QPContext, e: np.ndarray, u2: np.ndarray,
                      u2_des: np.ndarray, tau: np.ndarray, x: np.ndarray, jbar: np.ndarray,
                      lam: np.ndarray) -> dict:
        model, lay, kc = self.model, ctx.layout, self.config.kappa
        v, M, J = model.v, model.M, model.J
        u1 = np.zeros(model.nv)
        u1[6:] = tau
        for side in lay.stance:
            u1 += ctx.contact_jacobian_t(side) @ x[lay.foot_forces(side)]
        u_v = ctx.uv_a + ctx.uv_B @ u2
        p_null = float(v @ (u1 - u_v))
        p_damp = float(v @ (self.kd * v))
        coriolis = model.bias - model.tau_g
        return {
            "y1": model.com.copy(),
            "V": cert.storage(v, M, J, e, kc, self.alpha, model.mass),
            "H": cert.hamiltonian(v, M, e, kc),
            "output_error": float(np.linalg.norm(e)),
            "u2": u2.copy(),
            "tau_sq": float(tau @ tau),
            "p_null": p_null,
            "p_int": p_null - p_damp,
            "supply": cert.supply_rate(v, e, u2, J, self.kd, kc),
            "ot": cert.other_terms(v, e, u2, J, jbar, coriolis, self.kd, kc, self.alpha,
                                   model.mass),
            "lambda_err": float(np.abs(lam - model.mass * np.eye(3)).max() / model.mass),
            "nullspace_residual": float(np.abs(
                jbar.T @ (u1 - u_v)).max()) if lay.tau0.stop == lay.tau0.start else float(
                np.abs(u1 - u_v - nullspace_projector_t(J, jbar.T) @ x[lay.tau0]).max()),
        }
