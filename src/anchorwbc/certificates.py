"""Certificates of Theorem 1 and Corollary 1, evaluated along a run.

With e = y1 − y2 (true CoM minus CoM model, [m]), κ > 0 and K_D ≻ 0 of the interface (8):

* storage function (9):  V = (1/2κ) vᵀ M v + ‖e‖² + α vᵀ Jᵀ Λ e  [m²],
* Hamiltonian (10):      H = ½ vᵀ M v + κ ‖e‖²  [J],
* admissible α:          0 < α < 1/√(κ m / 2)  and  K_D/κ − α Jᵀ Λ J ⪰ α M,
* β with β ‖e‖² ≤ V: the proof takes β = λ_min(P(q)) of the matrix P of (9), which is
  tiny here (λ_min(M)/2κ ~ 1e-6, from the light wrist links); the tight constant for the
  *output* is the Schur complement the proof itself uses, β_e = 1 − κ m α²/2, since
  min_v V(v, e) = (1 − κ m α²/2) ‖e‖² (with Λ = m I).  Both are reported; ε uses β_e,
* "other terms" OT of the proof (with τ_ext = 0, as the controller knows no disturbance),
  so that V̇ ≤ −2ακ V + OT, and the precision (12)  ε = √(‖OT‖∞ / (2ακβ)),
* power balance of Ḣ (11)/(13), with u1 = u_V + Nᵀτ0 applied:
  Ḣ = (J K_D v − 2κ e)ᵀ u2 + vᵀ τ_ext + vᵀNᵀτ0 − vᵀ K_D v.
  (The paper's (13) prints the supply as (2κ e + J K_D v)ᵀ u2: differentiating U = ‖y1 − y2‖²
  with respect to x2 gives −2e, so the sign of the e-term is negative.)  Passivity
  (Corollary 1) needs the net internal power p_int = vᵀNᵀτ0 − vᵀK_D v ≤ 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg


@dataclass(frozen=True)
class AlphaBounds:
    """Upper bounds on α of Theorem 1 at one configuration."""

    schur: float  # 1/√(κ m / 2): V ≥ 0
    damping: float  # largest α with K_D/κ − α(M + Jᵀ Λ J) ⪰ 0

    @property
    def upper(self) -> float:
        return min(self.schur, self.damping)


def alpha_bounds(kappa: float, kd: np.ndarray, mass: float, M: np.ndarray,
                 J: np.ndarray) -> AlphaBounds:
    """Both admissibility bounds on α at the configuration of (M, J)."""
    schur = 1.0 / np.sqrt(kappa * mass / 2.0)
    lam = scipy.linalg.eigh(M + mass * (J.T @ J), np.diag(kd / kappa), eigvals_only=True)
    return AlphaBounds(float(schur), float(1.0 / lam.max()))


def storage(v: np.ndarray, M: np.ndarray, J: np.ndarray, e: np.ndarray, kappa: float,
            alpha: float, mass: float) -> float:
    """V of eq. (9) with Λ = m I [m²]."""
    return float(v @ M @ v / (2.0 * kappa) + e @ e + alpha * mass * (J @ v) @ e)


def hamiltonian(v: np.ndarray, M: np.ndarray, e: np.ndarray, kappa: float) -> float:
    """H of eq. (10) [J]."""
    return float(0.5 * v @ M @ v + kappa * (e @ e))


def beta(M: np.ndarray, J: np.ndarray, kappa: float, alpha: float, mass: float) -> float:
    """β = λ_min(P) of the proof of Theorem 1, P = [[M/2κ, α/2 JᵀΛ], [α/2 ΛJ, I]]."""
    nv = M.shape[0]
    p = np.zeros((nv + 3, nv + 3))
    p[:nv, :nv] = M / (2.0 * kappa)
    p[:nv, nv:] = 0.5 * alpha * mass * J.T
    p[nv:, :nv] = 0.5 * alpha * mass * J
    p[nv:, nv:] = np.eye(3)
    return float(np.linalg.eigvalsh(p)[0])


def beta_schur(kappa: float, alpha: float, mass: float) -> float:
    """β_e = 1 − κ m α²/2 = min over v of V(v, e)/‖e‖² (Λ = m I): the tight output bound."""
    return float(1.0 - kappa * mass * alpha**2 / 2.0)


def other_terms(v: np.ndarray, e: np.ndarray, u2: np.ndarray, J: np.ndarray,
                jbar: np.ndarray, coriolis: np.ndarray, kd: np.ndarray, kappa: float,
                alpha: float, mass: float) -> float:
    """OT of the proof of Theorem 1 with τ_ext = 0; ``jbar`` = M⁻¹JᵀΛ (nv, 3) and
    ``coriolis`` = C v."""
    jv = J @ v
    z1 = (-2.0 * u2 + alpha * mass * jv + alpha * jbar.T @ (kd * (J.T @ u2 - v))
          - alpha * jbar.T @ coriolis + 2.0 * alpha**2 * kappa * mass * jv)
    z2 = J @ (kd * v) / kappa - alpha * mass * jv
    return float(z1 @ e + z2 @ u2)


def supply_rate(v: np.ndarray, e: np.ndarray, u2: np.ndarray, J: np.ndarray,
                kd: np.ndarray, kappa: float) -> float:
    """(J K_D v − 2κ e)ᵀ u2 [W]: the power entering H through the CoM-model input."""
    return float((J @ (kd * v) - 2.0 * kappa * e) @ u2)


def precision(ot_max: float, alpha: float, kappa: float, beta_min: float) -> float:
    """ε of eq. (12) [m] from ‖OT‖∞ estimated over executed trajectories (Remark 4)."""
    return float(np.sqrt(max(ot_max, 0.0) / (2.0 * alpha * kappa * beta_min)))


@dataclass(slots=True)
class StepProducts:
    """The scalar products one control step's certificates are made of (e = y1 − y2,
    J̄ = M⁻¹JᵀΛ, B = K_D Jᵀ, C v = h − τ_g); :func:`step_products` forms them from vectors,
    a controller may pass its own (already computed) ones."""

    vmv: float  # vᵀ M v [J] (twice the kinetic energy)
    ee: float  # eᵀ e [m²]
    jv_e: float  # (J v)ᵀ e [m²/s]
    u2_e: float  # u2ᵀ e [m²/s]
    jv_u2: float  # (J v)ᵀ u2 [m²/s²]
    jkdv_u2: float  # (J K_D v)ᵀ u2 [W]
    vkdv: float  # vᵀ K_D v [W]
    e_jbar_b_u2: float  # eᵀ J̄ᵀ B u2
    kdv_cv_jbar_e: float  # (K_D v + C v)ᵀ J̄ e


def step_products(v: np.ndarray, e: np.ndarray, u2: np.ndarray, M: np.ndarray,
                  J: np.ndarray, jbar: np.ndarray, coriolis: np.ndarray,
                  kd: np.ndarray) -> StepProducts:
    """The :class:`StepProducts` of (v, e, u2) at the configuration of (M, J, J̄, C v)."""
    jv, kdv = J @ v, kd * v
    return StepProducts(
        vmv=float(v @ M @ v), ee=float(e @ e), jv_e=float(jv @ e), u2_e=float(u2 @ e),
        jv_u2=float(jv @ u2), jkdv_u2=float(J @ kdv @ u2), vkdv=float(v @ kdv),
        e_jbar_b_u2=float(e @ (jbar.T @ (kd[:, None] * J.T)) @ u2),
        kdv_cv_jbar_e=float((kdv + coriolis) @ (jbar @ e)))


def storage_of(p: StepProducts, kappa: float, alpha: float, mass: float) -> float:
    """V of eq. (9) with Λ = m I [m²]: vᵀMv/2κ + ‖e‖² + α m (Jv)ᵀe."""
    return p.vmv / (2.0 * kappa) + p.ee + alpha * mass * p.jv_e


def hamiltonian_of(p: StepProducts, kappa: float) -> float:
    """H of eq. (10) [J]: ½ vᵀMv + κ‖e‖²."""
    return 0.5 * p.vmv + kappa * p.ee


def supply_of(p: StepProducts, kappa: float) -> float:
    """The supply (J K_D v − 2κ e)ᵀ u2 of (13) [W] (cf. :func:`supply_rate`)."""
    return p.jkdv_u2 - 2.0 * kappa * p.u2_e


def internal_power_of(p: StepProducts, p_null: float) -> float:
    """p_int = vᵀNᵀτ0 − vᵀK_D v of (13) [W] from the null-space power p_null = vᵀNᵀτ0."""
    return p_null - p.vkdv


def other_terms_of(p: StepProducts, kappa: float, alpha: float, mass: float) -> float:
    """OT of the proof of Theorem 1 with τ_ext = 0 (cf. :func:`other_terms`): z1ᵀe + z2ᵀu2,
    z1 = −2u2 + αm(1 + 2ακ) Jv + α J̄ᵀ(K_D Jᵀu2 − K_D v − C v), z2 = J K_D v/κ − αm Jv."""
    return (-2.0 * p.u2_e + alpha * mass * (1.0 + 2.0 * alpha * kappa) * p.jv_e
            + alpha * (p.e_jbar_b_u2 - p.kdv_cv_jbar_e)
            + p.jkdv_u2 / kappa - alpha * mass * p.jv_u2)


def _finite(x: float) -> float | None:
    x = float(x)
    return x if np.isfinite(x) else None


def _finite_max(x: np.ndarray) -> float | None:
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    return float(x.max()) if x.size else None


def run_figures(log: dict[str, np.ndarray], M: np.ndarray, J: np.ndarray, mass: float,
                kappa: float, alpha: float) -> dict[str, float | None]:
    """The certificates' figures of a run from its log columns (``output_error``, ``V``,
    ``p_int``, ``p_null``, ``ot``, see :mod:`anchorwbc.recorder`): final and largest
    ‖y1 − y2‖ [m], V's peak and final value [m²], the largest internal and null-space
    powers [W], β at the configuration of (M, J) and β_e, ‖OT‖∞ over the run and the
    precision ε of (12) with each β [m] (Remark 4).  None where nothing finite was logged."""
    err, v = log["output_error"], log["V"]
    b, b_e = beta(M, J, kappa, alpha, mass), beta_schur(kappa, alpha, mass)
    ot = _finite_max(log["ot"])
    return {
        "final_output_error_m": _finite(err[-1]),
        "max_output_error_m": _finite_max(err),
        "v_peak": _finite(np.max(v)),
        "v_final": _finite(v[-1]),
        "v_final_over_peak": _finite(v[-1] / max(np.max(v), 1e-300)),
        "p_int_max_w": _finite_max(log["p_int"]),
        "p_null_max_w": _finite_max(log["p_null"]),
        "beta_min_eig_P": b,
        "beta_output": b_e,
        "ot_max": ot,
        "epsilon_estimate_m": None if ot is None else precision(ot, alpha, kappa, b_e),
        "epsilon_estimate_min_eig_P_m": None if ot is None else precision(ot, alpha, kappa, b),
    }
