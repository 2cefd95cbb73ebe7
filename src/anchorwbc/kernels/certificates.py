"""Kernels of the proposed controller's per-step certificate arithmetic (eq. 9-13).

:func:`step_products` forms the scalar products of one step that the certificate functions
of :mod:`anchorwbc.certificates` combine (the fields of
:class:`~anchorwbc.certificates.StepProducts`): vᵀMv (kinetic energy, 9-10), ‖e‖², (Jv)ᵀe,
u2ᵀe, (Jv)ᵀu2, (J K_D v)ᵀu2, vᵀK_D v, eᵀ(J̄ᵀK_D Jᵀ)u2 and (K_D v + C v)ᵀ(J̄ e) (the supply
and internal power of (13), the other terms OT of (12)), with e = y1 − y2.
:func:`interface_power` forms, from the solution, u1 − u_V = M v̇ + h + D v − u_V(u2) (the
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
def step_products(v: np.ndarray, m: np.ndarray, j: np.ndarray, kd: np.ndarray,
                  bias: np.ndarray, tau_g: np.ndarray, e: np.ndarray, u2: np.ndarray,
                  jb_b: np.ndarray, jbar_t: np.ndarray) -> tuple:
    """(vmv, ee, jv_e, u2_e, jv_u2, jkdv_u2, vkdv, e_jbar_b_u2, kdv_cv_jbar_e); ``j`` the CoM
    Jacobian (3, nv), ``jbar_t`` = J̄ᵀ (3, nv), ``jb_b`` = J̄ᵀ K_D Jᵀ (3, 3)."""
    jv = blas.mv(j, v)
    kdv = kd * v
    cv = bias - tau_g  # C v
    return (blas.vdot(v, blas.mv(m, v)), blas.vdot(e, e), blas.vdot(jv, e),
            blas.vdot(u2, e), blas.vdot(jv, u2), blas.vdot(blas.mv(j, kdv), u2),
            blas.vdot(v, kdv), blas.vdot(e, blas.mv(jb_b, u2)),
            blas.vdot(kdv + cv, blas.mtv(jbar_t, e)))


@jit
def interface_power(m: np.ndarray, qdd: np.ndarray, passive: np.ndarray, uv_a: np.ndarray,
                    uv_b_t: np.ndarray, u2: np.ndarray, v: np.ndarray,
                    jbar_t: np.ndarray) -> tuple:
    """(p_null, residual): du = M v̇ + (h + D v) − a − B u2 with u_V = a + B u2
    (``uv_b_t`` = Bᵀ, (3, nv)); p_null = vᵀdu, residual = ‖J̄ᵀ du‖∞."""
    du = blas.mv(m, qdd) + passive - uv_a - blas.mtv(uv_b_t, u2)
    r = blas.mv(jbar_t, du)
    res = 0.0
    for i in range(r.shape[0]):
        a = abs(r[i])
        if a > res or a != a:
            res = a
    return blas.vdot(v, du), res


def warmup() -> None:
    if not blas.AVAILABLE:
        return
    nv = 4
    v, m, j = np.ones(nv), np.eye(nv), np.ones((3, nv))
    step_products(v, m, j, v, v, v, np.ones(3), np.ones(3), np.eye(3), j)
    interface_power(m, v, v, v, j, np.ones(3), v, j)
