"""Kernels writing rows of the whole-body QP (eq. 17 and 21) in place.

:func:`dynamics_rows` writes the block [M | −Σ J_cᵀ] of the rigid-body dynamics (17),
M v̇ + h + D v = Sᵀτ + Σ J_cjᵀ f_cj, for the rows ``r0:r0 + k`` of M: the floating-base rows
of (17) itself and the actuated rows that define τ = T x + t0 in the torque limits (21)
(:meth:`anchorwbc.qp.context.QPContext.tau_affine`).  Pure copies and sign changes, so the
kernel is bit-identical to its NumPy form :func:`dynamics_rows_numpy`.

Sizes come from the arrays: the number of corner-force components of a foot is the row
count of its corner Jacobian stack (3 per contact point, whatever the number of points).
"""

from __future__ import annotations

import numpy as np

from anchorwbc.kernels import blas, jit


@jit
def dynamics_rows(out: np.ndarray, m: np.ndarray, corner_jac: np.ndarray, r0: int,
                  qdd0: int, src_rows: np.ndarray, dst_cols: np.ndarray) -> None:
    """out[:, qdd0:qdd0+nv] = M[r0:r0+k];  out[:, dst_cols[j]:+c] = −J_jᵀ[r0:r0+k] per foot.

    ``corner_jac`` is the model's stacked corner Jacobians (rows of all feet); stance foot
    j's block is its rows ``src_rows[j, 0]:src_rows[j, 1]`` (c = 3 × its contact points)."""
    _dynamics_rows(out, m, corner_jac, r0, qdd0, src_rows, dst_cols)


@jit
def _dynamics_rows(out: np.ndarray, m: np.ndarray, corner_jac: np.ndarray, r0: int,
                   qdd0: int, src_rows: np.ndarray, dst_cols: np.ndarray) -> None:
    """:func:`dynamics_rows` (called from kernels only)."""
    k = out.shape[0]
    nv = m.shape[1]
    for i in range(k):
        for c in range(nv):
            out[i, qdd0 + c] = m[r0 + i, c]
    for j in range(dst_cols.shape[0]):
        a, b, col = src_rows[j, 0], src_rows[j, 1], dst_cols[j]
        for i in range(k):
            for s in range(b - a):
                out[i, col + s] = -corner_jac[a + s, r0 + i]


def dynamics_rows_numpy(out: np.ndarray, m: np.ndarray, corner_jac: np.ndarray, r0: int,
                        qdd0: int, src_rows: np.ndarray, dst_cols: np.ndarray) -> None:
    """The NumPy reference form of :func:`dynamics_rows`."""
    k = out.shape[0]
    nv = m.shape[1]
    out[:, qdd0:qdd0 + nv] = m[r0:r0 + k]
    for j in range(dst_cols.shape[0]):
        a, b, col = src_rows[j, 0], src_rows[j, 1], dst_cols[j]
        np.negative(corner_jac[a:b, r0:r0 + k].T, out=out[:, col:col + b - a])


@jit
def constraint_rows(c: np.ndarray, cl: np.ndarray, cu: np.ndarray, lb: np.ndarray,
                    ub: np.ndarray, passive: np.ndarray, jbar_t: np.ndarray, uv_a: np.ndarray,
                    jbar_uv_b: np.ndarray, f_foot: float, load0: float, load1: float,
                    fz_min: float, fz_max: float, tau_scale: float, m: np.ndarray,
                    corner_jac: np.ndarray, src_rows: np.ndarray, dst_cols: np.ndarray,
                    qdd0: int, dyn_row: int, dyn_k: int, int_row: int, u2_col: int,
                    con_row: int, jac0: np.ndarray, jdv0: np.ndarray, jac1: np.ndarray,
                    jdv1: np.ndarray, load_row: int, fz_cols: np.ndarray, points: int,
                    tl_row: int, tau_max: np.ndarray, pas_row: int, margin: float,
                    slack_col: int, slack_scale: float, v: np.ndarray, kd: np.ndarray,
                    uv_bt: np.ndarray) -> None:
    """Every step's entries of the default constraint blocks and bounds, in place
    (:mod:`anchorwbc.qp.fused_rows`): the floating-base rows of (17) (``dyn_row``, ``dyn_k``
    rows), the reduced interface (18) (``int_row`` ≥ 0: J̄ᵀM on v̇, −J̄ᵀB on u2,
    J̄ᵀ(a − h − Dv)), the stance soles' contacts (19) (``con_row``; foot j's Jacobian and
    J̇v are ``jac0``/``jdv0``, ``jac1``/``jdv1``), the feet's load rows of (20)
    (``load_row``) and their corners' f_z bounds (first column ``fz_cols[j]``, stride 3), and
    the torque-limit rows (21) on τ = T x + t0 (``tl_row``), and the passivity row
    p_int − s ≤ −ζ vᵀK_D v (``pas_row`` ≥ 0: Mv on v̇, −Bᵀv on u2, −scale on the slack, hi
    (1 − ζ) vᵀK_D v − vᵀ(h + Dv − a); ``uv_bt`` is Bᵀ).  Each entry by the operations of the
    blocks' own ``fill`` (products through NumPy's BLAS): bit-identical to them."""
    nv = m.shape[1]
    nb = nv - tau_max.shape[0]
    feet = dst_cols.shape[0]
    _dynamics_rows(c[dyn_row:dyn_row + dyn_k], m, corner_jac, 0, qdd0, src_rows, dst_cols)
    for i in range(dyn_k):
        cl[dyn_row + i] = -passive[i]
        cu[dyn_row + i] = cl[dyn_row + i]
    if int_row >= 0:
        jm = blas.mm(jbar_t, False, m, False)  # J̄ᵀ M
        for i in range(3):
            for j in range(nv):
                c[int_row + i, qdd0 + j] = jm[i, j]
            for j in range(3):
                c[int_row + i, u2_col + j] = -jbar_uv_b[i, j]
        rhs = np.empty(nv)
        for j in range(nv):
            rhs[j] = uv_a[j] - passive[j]
        lo = blas.mv(jbar_t, rhs)  # J̄ᵀ (a − h − D v)
        for i in range(3):
            cl[int_row + i] = lo[i]
            cu[int_row + i] = lo[i]
    for k in range(feet):
        jac, jdv = (jac0, jdv0) if k == 0 else (jac1, jdv1)
        r = con_row + 6 * k
        for i in range(6):
            for j in range(nv):
                c[r + i, qdd0 + j] = jac[i, j]
            cl[r + i] = -jdv[i]
            cu[r + i] = -jdv[i]
        load = load0 if k == 0 else load1
        cu[load_row + k] = f_foot * load / (1.0 - load) if load < 1.0 else np.inf
        for p in range(points):
            lb[fz_cols[k] + 3 * p] = fz_min * load
            ub[fz_cols[k] + 3 * p] = fz_max
    _dynamics_rows(c[tl_row:tl_row + nv - nb], m, corner_jac, nb, qdd0, src_rows, dst_cols)
    for i in range(nv - nb):
        limit = tau_scale * tau_max[i]
        cl[tl_row + i] = -limit - passive[nb + i]
        cu[tl_row + i] = limit - passive[nb + i]
    if pas_row >= 0:
        _passivity_row(c[pas_row], cu, pas_row, m, v, kd, uv_bt, passive, uv_a, margin, qdd0,
                       u2_col, slack_col, slack_scale)


@jit
def _passivity_row(row: np.ndarray, cu: np.ndarray, r: int, m: np.ndarray, v: np.ndarray,
                   kd: np.ndarray, uv_bt: np.ndarray, passive: np.ndarray, uv_a: np.ndarray,
                   margin: float, qdd0: int, u2_col: int, slack_col: int,
                   slack_scale: float) -> None:
    """The reduced passivity row of :func:`anchorwbc.qp.constraints.passivity.passivity_row`
    into ``row`` (its other entries stay zero) and its upper limit into ``cu[r]``."""
    nv = v.shape[0]
    kdv = np.empty(nv)
    dp = np.empty(nv)
    for j in range(nv):
        kdv[j] = kd[j] * v[j]
        dp[j] = passive[j] - uv_a[j]
    kdv_v = (1.0 - margin) * blas.vdot(v, kdv)  # (1 − ζ) vᵀK_D v
    mv = blas.mv(m, v)
    btv = blas.mv(uv_bt, v)
    for j in range(nv):
        row[qdd0 + j] = mv[j]
    for i in range(3):
        row[u2_col + i] = -btv[i]
    if slack_col >= 0:
        row[slack_col] = -slack_scale
    cu[r] = kdv_v - blas.vdot(v, dp)


def warmup() -> None:
    out = np.zeros((2, 5))
    dynamics_rows(out, np.ones((2, 2)), np.ones((3, 2)), 0, 0, np.array([[0, 3]]),
                  np.array([2]))
    if blas.AVAILABLE:
        nv, n = 8, 8 + 24 + 3
        jac, z = np.zeros((6, nv)), np.zeros(nv)
        constraint_rows(np.zeros((40, n)), np.zeros(40), np.zeros(40), np.zeros(n), np.zeros(n),
                        z, np.ones((3, nv)), z, np.eye(3), 1.0, 0.5, 1.0, 0.0, 1.0, 1.0,
                        np.eye(nv), np.zeros((24, nv)), np.array([[0, 12], [12, 24]]),
                        np.array([8, 20]), 0, 0, 6, 6, 32, 9, jac, z[:6], jac, z[:6], 21,
                        np.array([10, 22]), 4, 23, np.ones(2), 39, 0.1, 34, 1.0, z + 1.0,
                        z + 1.0, np.ones((3, nv)))
