"""The proposed controller's per-step interface terms in one call (issue #24: the glue).

:meth:`anchorwbc.controllers.proposed.ProposedController.prepare` forms, at each step,

* u2_des = v_lip + K (x2 − p_lip) of the LIP interface (4),
* the energy-shaping interface (8) as u_V = a + B u2 with a = τ_g − 2κ Jᵀe − K_D v and
  B = K_D Jᵀ (e = y1 − x2),
* J̄ᵀ = m (M⁻¹ Jᵀ)ᵀ (Λ = m I for the CoM Jacobian) and J̄ᵀB, the reduced (18)'s u2 block.

:func:`interface_terms` does the same operations, through NumPy's own BLAS where NumPy
multiplies (:mod:`anchorwbc.kernels.blas`), from M⁻¹Jᵀ solved by MuJoCo beforehand: its
outputs are bit-identical to the NumPy form's (``tests/core/test_templates_interfaces.py``)
and laid out alike (B as the transpose of a C array, as NumPy's broadcast gives it).
"""

from __future__ import annotations

import numpy as np

from anchorwbc.kernels import blas, jit

AVAILABLE = blas.AVAILABLE


@jit
def interface_terms(x2: np.ndarray, p_lip: np.ndarray, v_lip: np.ndarray, gain: np.ndarray,
                    com: np.ndarray, tau_g: np.ndarray, jac: np.ndarray, v: np.ndarray,
                    kd: np.ndarray, two_kappa: float, minv_jt: np.ndarray, mass: float,
                    e: np.ndarray, u2_des: np.ndarray, uv_a: np.ndarray, uv_bt: np.ndarray,
                    jbar_t: np.ndarray, jb_b: np.ndarray) -> None:
    """Write e = y1 − x2, u2_des, a, Bᵀ (``uv_bt``, (3, nv)), J̄ᵀ (from ``minv_jt`` =
    (M⁻¹Jᵀ)ᵀ, (3, nv)) and J̄ᵀB (3, 3) in place (module docstring)."""
    d = np.empty(3)
    for i in range(3):
        e[i] = com[i] - x2[i]
        d[i] = x2[i] - p_lip[i]
    kx = blas.mv(gain, d)  # K (x2 − p_lip)
    for i in range(3):
        u2_des[i] = v_lip[i] + kx[i]
    jte = blas.mtv(jac, e)  # Jᵀ e
    nv = v.shape[0]
    for j in range(nv):
        uv_a[j] = tau_g[j] - two_kappa * jte[j] - kd[j] * v[j]
        for i in range(3):
            uv_bt[i, j] = kd[j] * jac[i, j]
            jbar_t[i, j] = minv_jt[i, j] * mass
    jb = blas.mm(jbar_t, False, uv_bt, True)  # J̄ᵀ B
    for i in range(3):
        for j in range(3):
            jb_b[i, j] = jb[i, j]


def warmup() -> None:
    if not AVAILABLE:
        return
    nv, z3 = 8, np.zeros(3)
    interface_terms(z3, z3, z3, -np.eye(3), z3, np.zeros(nv), np.ones((3, nv)), np.ones(nv),
                    np.ones(nv), 2.0, np.ones((3, nv)), 1.0, np.empty(3), np.empty(3),
                    np.empty(nv), np.empty((3, nv)), np.empty((3, nv)), np.empty((3, 3)))
