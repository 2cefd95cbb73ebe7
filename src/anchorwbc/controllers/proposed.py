"""The proposed approximate-simulation whole-body controller (paper Section III-C).

Each control step (default 200 Hz):

1. the nominal model is updated at the estimated state (q, v);
2. u2_des = v_lip + K (x2 − p_lip) by the LIP interface (4);
3. the QP (15)-(21) is assembled for the current contact structure and solved: u2 is a
   decision variable, and (18) ties the whole-body input to the energy-shaping interface
   u_V(x1, x2, u2) of eq. (8) up to null-space torques;
4. the CoM model Σ2 (3) is integrated with the *optimised* u2: x2 ← x2 + Δt u2 (on a failed
   solve, with u2_des);
5. the certificates (9), (10), (12), (13) are logged.

Fallback on a failed solve: see :mod:`anchorwbc.controllers.wbc`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import mujoco
import numpy as np

from anchorwbc import certificates as cert
from anchorwbc import kernels
from anchorwbc.controllers.base import ControlReference, register
from anchorwbc.controllers.wbc import TaskWeights, WbcConfig, WholeBodyController
from anchorwbc.interfaces import EnergyShapingInterface, check_hurwitz, lip_interface
from anchorwbc.kernels import certificates as _cert_kernels
from anchorwbc.kernels import interface as _iface_kernels
from anchorwbc.model import NominalModel
from anchorwbc.qp.constraints import (
    InterfaceConstraint,
    InterfaceTerms,
    nullspace_projector_t,
)
from anchorwbc.qp.context import QPContext, StepTargets
from anchorwbc.qp.layout import VariableLayout
from anchorwbc.qp.solver import QPResult
from anchorwbc.qp.tasks import ComInputTask, Regularization
from anchorwbc.templates import ComIntegrator
from anchorwbc.types import Fraction, Negative, NonNegative, Positive

__all__ = ["ProposedConfig", "ProposedController", "TaskWeights"]


@dataclass
class ProposedConfig(WbcConfig):
    """Parameters of the proposed controller; defaults from the paper where it gives them."""

    kappa: Positive = 5000.0  # κ of (8) [N/m]
    kd: Positive = 1000.0  # K_D = kd I of (8) [N s/m]
    lip_gain: Negative = -15.0  # K = lip_gain I of (4) [1/s], negative (Hurwitz)
    com_input_weight: NonNegative = 1e6  # w1 of (15) [(m/s)^-2]
    formulation: Literal["reduced", "full"] = "reduced"  # 3 rows of (18), or 36 with τ0
    reg_tau0: NonNegative = 1e-12  # full formulation only: makes τ0 unique (numerical)
    alpha_fraction: Fraction = 0.5  # α = alpha_fraction × its upper bound at the first state

    def validate(self) -> None:
        super().validate()
        if self.kappa <= 0 or self.kd <= 0:
            raise ValueError("kappa and kd must be positive (Theorem 1)")
        if self.formulation not in ("reduced", "full"):
            raise ValueError("formulation must be 'reduced' or 'full'")
        if not 0.0 < self.alpha_fraction < 1.0:
            raise ValueError("alpha_fraction must be in (0, 1)")
        check_hurwitz(self.lip_gain * np.eye(3))


@register("proposed")
class ProposedController(WholeBodyController):
    """Approximate-simulation whole-body QP (15)-(21) with the interface constraint (18)."""

    name = "proposed"
    config_class = ProposedConfig
    config: ProposedConfig

    def __init__(self, model: NominalModel, config: ProposedConfig | None = None) -> None:
        super().__init__(model, config or ProposedConfig())
        self.interface = EnergyShapingInterface(self.config.kappa, self.config.kd)
        self.kd = self.interface.kd_diag(model.nv).copy()
        self.gain = self.config.lip_gain * np.eye(3)
        self.com_model = ComIntegrator()
        self.alpha = 0.0
        self.alpha_bounds: cert.AlphaBounds | None = None
        self._full = self.config.formulation == "full"
        self._compiled = False  # certificate kernels usable this step (set by prepare)
        # the interface terms by one kernel call (bit-identical to prepare's NumPy form)
        self._fused_prepare = (kernels.ENABLED and _iface_kernels.AVAILABLE
                               and _cert_kernels.AVAILABLE and model.J.flags.c_contiguous)

    # -- QP structure -------------------------------------------------------------------
    def layout(self, stance: tuple[str, ...]) -> VariableLayout:
        return VariableLayout(self.model.nv, self.model.nu, stance, with_tau0=self._full,
                              with_tau=self._full or not self.config.eliminate_tau,
                              points_per_foot=self.model.points_per_foot)

    def extra_constraints(self) -> list:
        return [InterfaceConstraint(full=self._full)]

    def primary_tasks(self) -> list:
        tasks = [ComInputTask(self.config.com_input_weight)]
        if self._full:
            tasks.append(Regularization("tau0", self.config.reg_tau0))
        return tasks

    # -- run ----------------------------------------------------------------------------
    def run_meta(self) -> dict[str, float]:
        """α and its two bounds (Theorem 1), κ and K_D of the run."""
        bounds = self.alpha_bounds
        return {"alpha": self.alpha, "alpha_upper_schur": bounds.schur,
                "alpha_upper_damping": bounds.damping, "kappa": self.config.kappa,
                "kd": self.config.kd}

    def summary(self, log: dict[str, np.ndarray]) -> dict:
        """α, its bounds and the certificates' figures of the run
        (:func:`anchorwbc.certificates.run_figures`, β at the last configuration)."""
        bounds, model = self.alpha_bounds, self.model
        return {"alpha": self.alpha, "alpha_upper_schur": bounds.schur,
                "alpha_upper_damping": bounds.damping,
                **cert.run_figures(log, model.M, model.J, model.mass, self.config.kappa,
                                   self.alpha)}

    def reset(self, q: np.ndarray, v: np.ndarray, t: float = 0.0) -> None:
        """Start a run: x2 at the (estimated) CoM, α fixed at this configuration."""
        super().reset(q, v, t)
        self.com_model = ComIntegrator(self.model.com.copy())
        self.alpha_bounds = cert.alpha_bounds(self.config.kappa, self.kd, self.model.mass,
                                              self.model.M, self.model.J)
        self.alpha = self.config.alpha_fraction * self.alpha_bounds.upper

    def prepare(self, ref: ControlReference) -> tuple[StepTargets, InterfaceTerms]:
        """u2_des of (4) and the interface (8)'s terms at this step's state."""
        if self._fused_prepare:
            return self._prepare_compiled(ref)
        model = self.model
        x2 = self.com_model.x2
        self._x2 = x2.copy()
        self._e = model.com - x2
        self._u2_des = lip_interface(x2, ref.p_lip, ref.v_lip, self.gain)
        uv_a, uv_b = self.interface.affine(model.tau_g, model.J, self._e, model.v, self.kd)
        # J̄ = M⁻¹ Jᵀ Λ with Λ = (J M⁻¹ Jᵀ)⁻¹ = m I for the CoM Jacobian (tested to 1e-8)
        self._jbar = model.solve_M(model.J.T) * model.mass  # (nv, 3)
        jbar_t = self._jbar.T
        self._jb_b = jbar_t.dot(uv_b)  # J̄ᵀ K_D Jᵀ (3, 3)
        terms = InterfaceTerms(uv_a, uv_b, jbar_t, self.kd, self._jb_b)
        # the certificate kernels re-issue NumPy's BLAS calls for these operand layouts
        self._compiled = (kernels.ENABLED and _cert_kernels.AVAILABLE
                          and jbar_t.flags.c_contiguous and uv_b.flags.f_contiguous
                          and model.J.flags.c_contiguous and model.M.flags.c_contiguous)
        return StepTargets(u2_des=self._u2_des), terms

    def _prepare_compiled(self, ref: ControlReference) -> tuple[StepTargets, InterfaceTerms]:
        """:meth:`prepare` by :func:`anchorwbc.kernels.interface.interface_terms` (the same
        bits, the same layouts; M⁻¹Jᵀ by MuJoCo's sparse factor first)."""
        model, nv = self.model, self.model.nv
        x2 = self.com_model.x2
        self._x2 = x2.copy()
        minv_jt = np.empty((3, nv))
        mujoco.mj_solveM(model.model, model.data, minv_jt, model.J)  # (M⁻¹Jᵀ)ᵀ
        e, u2_des, uv_a = np.empty(3), np.empty(3), np.empty(nv)
        uv_bt, jbar_t, jb_b = np.empty((3, nv)), np.empty((3, nv)), np.empty((3, 3))
        _iface_kernels.interface_terms(
            x2, np.asarray(ref.p_lip, dtype=float), np.asarray(ref.v_lip, dtype=float),
            self.gain, model.com, model.tau_g, model.J, model.v, self.kd,
            2.0 * self.interface.kappa, minv_jt, model.mass, e, u2_des, uv_a, uv_bt, jbar_t,
            jb_b)
        self._e, self._u2_des, self._jb_b = e, u2_des, jb_b
        self._jbar = jbar_t.T
        self._compiled = True  # the certificate kernels' layouts, as checked in prepare
        return (StepTargets(u2_des=u2_des),
                InterfaceTerms(uv_a, uv_bt.T, jbar_t, self.kd, jb_b))

    def finish(self, ctx: QPContext, x: np.ndarray, result: QPResult) -> dict:
        u2 = x[ctx.layout.u2].copy() if result.ok else self._u2_des.copy()
        self.com_model.step(u2, self.control_dt)
        log = self._certificates(ctx, u2, x)
        if not result.ok:  # no solution: the solution-dependent powers are unknown
            log.update(p_null=np.nan, p_int=np.nan, interface_residual=np.nan)
        return log

    def _certificates(self, ctx: QPContext, u2: np.ndarray, x: np.ndarray) -> dict:
        """The certificates (9), (10), (12), (13) of this step by the scalar functions of
        :mod:`anchorwbc.certificates`, from products of quantities already computed (tests
        compare them with the module's reference definitions)."""
        model, lay, kc, alpha = self.model, ctx.layout, self.config.kappa, self.alpha
        terms = ctx.interface
        # u1 = Sᵀτ + Σ J_cᵀ f = M v̇ + h + D v by the dynamics (17) of the solution, and
        # u1 − u_V = Nᵀτ0
        if self._compiled:  # the products and (reduced) the power in one kernel call
            *products, p_null, res = _cert_kernels.step_terms(
                model.v, model.M, model.J, self.kd, model.bias, model.tau_g, self._e, u2,
                self._jb_b, terms.jbar_t, not self._full, x[lay.qdd], ctx.passive,
                terms.uv_a, terms.uv_B.T)
            prod = cert.StepProducts(*products)
        else:
            prod = self._products(u2)
        if self._full or not self._compiled:
            du = model.M.dot(x[lay.qdd]) + ctx.passive - terms.uv_a - terms.uv_B.dot(u2)
            p_null = float(model.v.dot(du))
            if self._full:
                residual = du - nullspace_projector_t(model.J, terms.jbar_t) @ x[lay.tau0]
            else:
                residual = terms.jbar_t.dot(du)
            res = float(np.abs(residual).max())
        return {
            "y1_est": model.com.copy(), "y2": self._x2, "u2_des": self._u2_des, "u2": u2,
            "alpha": alpha,
            "V": cert.storage_of(prod, kc, alpha, model.mass),  # (9)
            "H": cert.hamiltonian_of(prod, kc),  # (10)
            "output_error": math.sqrt(prod.ee),
            "p_null": p_null,
            "p_int": cert.internal_power_of(prod, p_null),  # (13)
            "supply": cert.supply_of(prod, kc),  # (13)
            "ot": cert.other_terms_of(prod, kc, alpha, model.mass),  # for (12)
            "interface_residual": res,
        }

    def _products(self, u2: np.ndarray) -> cert.StepProducts:
        """The step's :class:`~anchorwbc.certificates.StepProducts` (NumPy form), reusing J̄
        and J̄ᵀK_DJᵀ of :meth:`prepare`."""
        model, e = self.model, self._e
        v = model.v
        jv, kdv = model.J.dot(v), self.kd * v
        cv = model.bias - model.tau_g  # C v
        return cert.StepProducts(
            vmv=float(v.dot(model.M.dot(v))), ee=float(e.dot(e)), jv_e=float(jv.dot(e)),
            u2_e=float(u2.dot(e)), jv_u2=float(jv.dot(u2)),
            jkdv_u2=float(model.J.dot(kdv).dot(u2)), vkdv=float(v.dot(kdv)),
            e_jbar_b_u2=float(e.dot(self._jb_b.dot(u2))),
            kdv_cv_jbar_e=float((kdv + cv).dot(self._jbar.dot(e))))
