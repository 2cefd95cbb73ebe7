"""Interfaces between the levels of the model hierarchy.

* :func:`lip_interface` — eq. (4): u2 = v_lip + K (x2 − p_lip), with K Hurwitz (so the
  default K = −15 I; a *positive* gain here would be unstable).  It makes Σ2 approximately
  simulate Σ3 (Girard & Pappas; Kurtz et al., ACC 2020).
* :class:`EnergyShapingInterface` — eq. (8): u_V(x1, x2, u2) = τ_g − 2κ J^T (y1 − y2)
  − K_D (v − J^T u2), the energy-shaping input that makes Σ1 approximately simulate Σ2
  (Theorem 1).  It is affine in u2: u_V = a + B u2 with a = τ_g − 2κJ^T e − K_D v and
  B = K_D J^T.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def lip_interface(
    x2: np.ndarray, p_lip: np.ndarray, v_lip: np.ndarray, gain: np.ndarray
) -> np.ndarray:
    """Eq. (4): u2 = v_lip + K (x2 − p_lip) [m/s]; ``gain`` is the (3, 3) Hurwitz K."""
    return np.asarray(v_lip) + np.dot(gain, np.asarray(x2) - np.asarray(p_lip))


def check_hurwitz(gain: np.ndarray) -> None:
    """Raise ``ValueError`` unless every eigenvalue of ``gain`` has negative real part."""
    eig = np.linalg.eigvals(gain)
    if np.any(eig.real >= 0.0):
        raise ValueError(
            f"interface gain K of eq. (4) must be Hurwitz (eigenvalues {eig}); "
            "use a negative definite K such as -15*I"
        )


@dataclass(frozen=True)
class EnergyShapingInterface:
    """Eq. (8) with stiffness κ [N/m per (m of CoM error), i.e. 1/m^2 scaling of H] and
    damping K_D (diagonal, (nv,)) [N s/m, N m s/rad]."""

    kappa: float = 5000.0
    kd: float | np.ndarray = 1000.0

    def kd_diag(self, nv: int) -> np.ndarray:
        kd = np.broadcast_to(np.asarray(self.kd, dtype=float), (nv,))
        if np.any(kd <= 0.0):
            raise ValueError("K_D of eq. (8) must be positive definite")
        return kd

    def affine(
        self, tau_g: np.ndarray, jac: np.ndarray, error: np.ndarray, v: np.ndarray,
        kd: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """(a, B) with u_V = a + B u2; ``error`` is y1 − y2 [m], ``jac`` the CoM Jacobian J.

        ``kd`` may pass a precomputed :meth:`kd_diag` (the controller's hot path does)."""
        kd = self.kd_diag(v.shape[0]) if kd is None else kd
        jt = jac.T
        a = tau_g - (2.0 * self.kappa) * jt.dot(error) - kd * v
        b = kd[:, None] * jt
        return a, b

    def __call__(
        self, tau_g: np.ndarray, jac: np.ndarray, error: np.ndarray, v: np.ndarray,
        u2: np.ndarray,
    ) -> np.ndarray:
        """u_V(x1, x2, u2) of eq. (8) [N, N m]."""
        a, b = self.affine(tau_g, jac, error, v)
        return a + b @ u2
