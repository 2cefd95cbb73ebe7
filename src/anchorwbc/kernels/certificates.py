"""Kernels of the proposed controller's per-step certificate arithmetic (eq. 9-13).

:func:`step_terms` forms the scalar products of one step that the certificate functions
of :mod:`anchorwbc.certificates` combine (the fields of
:class:`~anchorwbc.certificates.StepProducts`): vᵀMv (kinetic energy, 9-10), ‖e‖², (Jv)ᵀe,
u2ᵀe, (Jv)ᵀu2, (J K_D v)ᵀu2, vᵀK_D v, eᵀ(J̄ᵀK_D Jᵀ)u2 and (K_D v + C v)ᵀ(J̄ e) (the supply
and internal power of (13), the other terms OT of (12)), with e = y1 − y2.
With ``power`` it also forms, from the solution, u1 − u_V = M v̇ + h + D v − u_V(u2) (the
dynamics (17) of the solution minus the interface (8)): its power vᵀ(u1 − u_V) (p_null) and
the residual ‖J̄ᵀ(u1 − u_V)‖∞ of the reduced (18).

The products go through NumPy's own BLAS with NumPy's conventions
(:mod:`anchorwbc.kernels.blas`) in the order of the NumPy form
(``ProposedController._products`` and ``_certificates``): bit-identical.
"""

from __future__ import annotations

import numpy as np

from anchorwbc.kernels import blas, jit

AVAILABLE = blas.AVAILABLE


@jit
def step_terms(v: np.ndarray, m: np.ndarray, j: np.ndarray, kd: np.ndarray,
               bias: np.ndarray, tau_g: np.ndarray, e: np.ndarray, u2: np.ndarray,
               jb_b: np.ndarray, jbar_t: np.ndarray, power: bool, qdd: np.ndarray,
               passive: np.ndarray, uv_a: np.ndarray, uv_b_t: np.ndarray) -> tuple:
    """(vmv, ee, jv_e, u2_e, jv_u2, jkdv_u2, vkdv, e_jbar_b_u2, kdv_cv_jbar_e, p_null,
    residual) of one step in one call; ``j`` the CoM Jacobian (3, nv), ``jbar_t`` = J̄ᵀ
    (3, nv), ``jb_b`` = J̄ᵀ K_D Jᵀ (3, 3).

    With ``power`` (the reduced formulation) also du = M v̇ + (h + D v) − a − B u2, with
    u_V = a + B u2 (``uv_b_t`` = Bᵀ, (3, nv)), p_null = vᵀdu and residual = ‖J̄ᵀ du‖∞;
    without, those two are NaN (the caller forms them)."""
    jv = blas.mv(j, v)
    kdv = kd * v
    cv = bias - tau_g  # C v
    vmv = blas.vdot(v, blas.mv(m, v))
    ee, jv_e, u2_e = blas.vdot(e, e), blas.vdot(jv, e), blas.vdot(u2, e)
    jv_u2, jkdv_u2 = blas.vdot(jv, u2), blas.vdot(blas.mv(j, kdv), u2)
    vkdv, e_jbar_b_u2 = blas.vdot(v, kdv), blas.vdot(e, blas.mv(jb_b, u2))
    kdv_cv_jbar_e = blas.vdot(kdv + cv, blas.mtv(jbar_t, e))
    p_null, res = np.nan, np.nan
    if power:
        du = blas.mv(m, qdd) + passive - uv_a - blas.mtv(uv_b_t, u2)
        r = blas.mv(jbar_t, du)
        res = 0.0
        for i in range(r.shape[0]):
            a = abs(r[i])
            if a > res or a != a:
                res = a
        p_null = blas.vdot(v, du)
    return (vmv, ee, jv_e, u2_e, jv_u2, jkdv_u2, vkdv, e_jbar_b_u2, kdv_cv_jbar_e, p_null,
            res)


def warmup() -> None:
    if not blas.AVAILABLE:
        return
    nv = 4
    v, m, j = np.ones(nv), np.eye(nv), np.ones((3, nv))
    for power in (True, False):
        step_terms(v, m, j, v, v, v, np.ones(3), np.ones(3), np.eye(3), j, power, v, v, v, j)
