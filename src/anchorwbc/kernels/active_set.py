"""Kernels of the verified active-set warm start (:mod:`anchorwbc.qp.active_set`).

:func:`woodbury` and :func:`candidate` are its range-space solve for the structured
Hessian H = D + RᵀR of the whole-body QP (the cost of eq. 15/16 and the tasks): with
Q = L_K⁻¹ R D⁻¹ and L_K the Cholesky factor of K = I + R D⁻¹ Rᵀ (Woodbury),
H⁻¹ = D⁻¹ − QᵀQ; for the working set W (rows A_W, limits b_W) the Schur system
S ν = −b_W − A_W H⁻¹ g with S = A_W H⁻¹ A_Wᵀ gives ν, then y = g + A_Wᵀν and
x = −H⁻¹ y, then the KKT verdict below.  Their products go through NumPy's own BLAS and
SciPy's own LAPACK with NumPy's call conventions (:mod:`anchorwbc.kernels.blas`), so they
are bit-identical to the NumPy form (:class:`anchorwbc.qp.range_space.InverseHessian` and
:class:`anchorwbc.qp.active_set.ActiveSetWarmStart`'s ``_warm``).

For a candidate (x, ν) of the working set W (indices ``index`` into the stack
[bounds; rows] with their ``sign``: 0 for equality rows, ±1 for an active upper/lower
inequality), :func:`kkt_verdict` checks the KKT conditions of the full QP

    z = [I; C] x within [lower, upper] outside W        (primal feasibility)
    sign_i ν_i ≥ 0 on W                                 (dual feasibility)
    ``|z_W − b_W|`` small                                    (working rows hold)
    ``|H x + g + A_Wᵀ ν|`` small                             (stationarity, given as ``stat``)

with the tolerances of :class:`~anchorwbc.qp.active_set.ActiveSetWarmStart`, and otherwise
returns the corrected inequality part of W (one primal-dual active-set step: entries with a
wrong-sign multiplier leave, violated bounds and rows enter, sorted by index).  The products
(z, stat) are computed by the caller in NumPy; the kernel does only comparisons, max/min
and integer bookkeeping, hence is bit-identical to its NumPy form :func:`kkt_verdict_numpy`.
"""

from __future__ import annotations

import numpy as np

from anchorwbc.kernels import blas, jit


@jit
def _verdict(z: np.ndarray, lower: np.ndarray, upper: np.ndarray, index: np.ndarray,
                sign: np.ndarray, side: np.ndarray, nu: np.ndarray, b: np.ndarray,
                stat: np.ndarray, y: np.ndarray, tol: float, residual_rtol: float,
                dual_rtol: float, stationarity_rtol: float,
                ) -> tuple[bool, np.ndarray, np.ndarray]:
    """(accepted, active, side): ``accepted`` when the KKT conditions hold; otherwise the
    corrected inequality entries (indices ascending) and their sides."""
    size = z.shape[0]
    finite = True  # a NaN anywhere rejects the candidate (as NaN comparisons do in NumPy)
    for arr in (z, nu, b, stat, y):
        for i in range(arr.shape[0]):
            if arr[i] != arr[i]:
                finite = False
    in_ws = np.zeros(size, np.bool_)
    for i in range(index.shape[0]):
        in_ws[index[i]] = True
    excess = -np.inf
    for i in range(size):
        if not in_ws[i]:
            e = max(z[i] - upper[i], lower[i] - z[i])
            if e > excess:
                excess = e
    nu_max = 0.0
    worst = np.inf
    for i in range(nu.shape[0]):
        nu_max = max(nu_max, abs(nu[i]))
        worst = min(worst, sign[i] * nu[i])
    if nu.shape[0] == 0:
        worst = 0.0
    res, b_max = 0.0, 0.0
    for i in range(index.shape[0]):
        res = max(res, abs(z[index[i]] - b[i]))
        b_max = max(b_max, abs(b[i]))
    stat_max, y_max = 0.0, 0.0
    for i in range(stat.shape[0]):
        stat_max = max(stat_max, abs(stat[i]))
        y_max = max(y_max, abs(y[i]))
    dual_tol = -dual_rtol * (1.0 + nu_max)
    if (finite and excess <= tol and worst >= dual_tol and res <= tol + residual_rtol * b_max
            and stat_max <= stationarity_rtol * (1.0 + y_max)):
        return True, np.zeros(0, np.int64), np.zeros(0)
    # one primal-dual active-set step
    neq = 0
    for i in range(sign.shape[0]):
        if sign[i] == 0.0:
            neq += 1
    n_act = index.shape[0] - neq
    active = np.empty(n_act + size, np.int64)
    sides = np.empty(n_act + size)
    k = 0
    for i in range(neq, index.shape[0]):
        if not sign[i] * nu[i] < dual_tol:
            active[k] = index[i]
            sides[k] = side[i]
            k += 1
    for i in range(size):
        if not in_ws[i] and z[i] - upper[i] > tol:
            active[k] = i
            sides[k] = 1.0
            k += 1
    for i in range(size):
        if not in_ws[i] and lower[i] - z[i] > tol:
            active[k] = i
            sides[k] = -1.0
            k += 1
    order = np.argsort(active[:k], kind="mergesort")
    return False, active[:k][order], sides[:k][order]


@jit
def kkt_verdict(z: np.ndarray, lower: np.ndarray, upper: np.ndarray, index: np.ndarray,
                sign: np.ndarray, side: np.ndarray, nu: np.ndarray, b: np.ndarray,
                stat: np.ndarray, y: np.ndarray, tol: float, residual_rtol: float,
                dual_rtol: float, stationarity_rtol: float,
                ) -> tuple[bool, np.ndarray, np.ndarray]:
    """(accepted, active, side): ``accepted`` when the KKT conditions hold; otherwise the
    corrected inequality entries (indices ascending) and their sides.

    (The entry point for Python; :func:`candidate` calls the same code.  A cached numba
    function that other cached kernels also call cannot be called from Python as well:
    numba 0.68 then fails to box its results, "'descr' is NULL".)"""
    return _verdict(z, lower, upper, index, sign, side, nu, b, stat, y, tol, residual_rtol,
                    dual_rtol, stationarity_rtol)


def kkt_verdict_numpy(z: np.ndarray, lower: np.ndarray, upper: np.ndarray, index: np.ndarray,
                      sign: np.ndarray, side: np.ndarray, nu: np.ndarray, b: np.ndarray,
                      stat: np.ndarray, y: np.ndarray, tol: float, residual_rtol: float,
                      dual_rtol: float, stationarity_rtol: float,
                      ) -> tuple[bool, np.ndarray, np.ndarray]:
    """The NumPy reference form of :func:`kkt_verdict` (the warm start's original code)."""
    excess = np.maximum(z - upper, lower - z)  # > 0 outside [lower, upper]
    excess[index] = -np.inf  # working entries: checked by their residual below
    worst_sign = float((sign * nu).min()) if nu.size else 0.0
    nu_max = float(np.abs(nu).max()) if nu.size else 0.0
    if (excess.max() <= tol
            and worst_sign >= -dual_rtol * (1.0 + nu_max)
            and float(np.abs(z[index] - b).max()) <= tol + residual_rtol
            * float(np.abs(b).max())
            and float(np.abs(stat).max()) <= stationarity_rtol * (
                1.0 + float(np.abs(y).max()))):
        return True, np.zeros(0, np.int64), np.zeros(0)
    above, below = z - upper > tol, lower - z > tol
    above[index] = False
    below[index] = False
    wrong = sign * nu < -dual_rtol * (1.0 + nu_max)
    neq = index.shape[0] - int(np.count_nonzero(sign))
    keep = ~wrong[neq:]
    active = np.concatenate([index[neq:][keep], np.flatnonzero(above),
                             np.flatnonzero(below)])
    sides = np.concatenate([side[neq:][keep], np.ones(np.count_nonzero(above)),
                            -np.ones(np.count_nonzero(below))])
    order = np.argsort(active, kind="stable")
    return False, active[order], sides[order]


@jit
def woodbury(h_rows: np.ndarray, h_diag: np.ndarray, g: np.ndarray,
             ) -> tuple[bool, np.ndarray, np.ndarray, np.ndarray]:
    """(ok, D⁻¹, Qᵀ (n, r), Q g) of H = diag(h_diag) + h_rowsᵀ h_rows; ok is False when K is
    not positive definite."""
    return _woodbury(h_rows, h_diag, g)


@jit
def _woodbury(h_rows: np.ndarray, h_diag: np.ndarray, g: np.ndarray,
              ) -> tuple[bool, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`woodbury` (called from kernels only)."""
    dinv = 1.0 / h_diag
    rd = h_rows * dinv  # R D⁻¹ (r, n)
    cap = blas.mm(rd, False, h_rows, True)
    for i in range(cap.shape[0]):
        cap[i, i] += 1.0  # K = I + R D⁻¹ Rᵀ
    lf, info = blas.cholesky_lower_f(cap)
    if info != 0:
        return False, dinv, rd, g
    qt, _ = blas.trsm_lower_f(lf, rd)  # Q = L_K⁻¹ R D⁻¹, stored as Qᵀ
    return True, dinv, qt, blas.mtv(qt, g)


@jit
def candidate(stack: np.ndarray, flat: np.ndarray, lower: np.ndarray, upper: np.ndarray,
              index: np.ndarray, limit: np.ndarray, sign: np.ndarray, side: np.ndarray,
              g: np.ndarray, dinv: np.ndarray, qt: np.ndarray, qg: np.ndarray,
              h_rows: np.ndarray, h_diag: np.ndarray, tol: float, residual_rtol: float,
              dual_rtol: float, stationarity_rtol: float,
              ) -> tuple[int, np.ndarray, bool, np.ndarray, np.ndarray]:
    """The working set's candidate and its verdict: (status, x, accepted, active, side);
    status 0: solved, 1: S not positive definite, 2: a limit of W is infinite (nothing
    solved)."""
    return _candidate(stack, flat, lower, upper, index, limit, sign, side, g, dinv, qt, qg,
                      h_rows, h_diag, tol, residual_rtol, dual_rtol, stationarity_rtol)


@jit
def _candidate(stack: np.ndarray, flat: np.ndarray, lower: np.ndarray, upper: np.ndarray,
               index: np.ndarray, limit: np.ndarray, sign: np.ndarray, side: np.ndarray,
               g: np.ndarray, dinv: np.ndarray, qt: np.ndarray, qg: np.ndarray,
               h_rows: np.ndarray, h_diag: np.ndarray, tol: float, residual_rtol: float,
               dual_rtol: float, stationarity_rtol: float,
               ) -> tuple[int, np.ndarray, bool, np.ndarray, np.ndarray]:
    """:func:`candidate` (called from kernels only)."""
    k, n = index.shape[0], stack.shape[1]
    b = np.empty(k)
    for i in range(k):
        b[i] = flat[limit[i]]
        if not np.isfinite(b[i]):
            return 2, np.zeros(0), False, np.zeros(0, np.int64), np.zeros(0)
    a = np.empty((k, n))
    for i in range(k):
        a[i] = stack[index[i]]
    ad = a * dinv
    qa = blas.mm(qt, True, a, True)  # Q Aᵀ (r, k)
    s = blas.mm(ad, False, a, True) - blas.gram_t(qa)  # A H⁻¹ Aᵀ
    ahg = blas.mv(ad, g) - blas.mtv(qa, qg)  # A H⁻¹ g
    nu, info = blas.posv_lower(s, -b - ahg)
    if info != 0:
        return 1, np.zeros(0), False, np.zeros(0, np.int64), np.zeros(0)
    y = g + blas.mtv(a, nu)
    x = blas.mv(qt, blas.mtv(qt, y)) - dinv * y  # −H⁻¹ y
    z = blas.mv(stack, x)
    stat = h_diag * x + blas.mtv(h_rows, blas.mv(h_rows, x)) + y
    ok, active, sides = _verdict(z, lower, upper, index, sign, side, nu, b, stat, y, tol,
                                 residual_rtol, dual_rtol, stationarity_rtol)
    return 0, x, ok, active, sides


@jit
def warm_first(stack: np.ndarray, flat: np.ndarray, lower: np.ndarray, upper: np.ndarray,
               index: np.ndarray, limit: np.ndarray, sign: np.ndarray, side: np.ndarray,
               g: np.ndarray, h_rows: np.ndarray, h_diag: np.ndarray, tol: float,
               residual_rtol: float, dual_rtol: float, stationarity_rtol: float,
               x_out: np.ndarray, dinv_out: np.ndarray, qt_out: np.ndarray,
               qg_out: np.ndarray, active_out: np.ndarray,
               side_out: np.ndarray) -> tuple[int, bool, int]:
    """:func:`woodbury` then :func:`candidate` of the working set in one call, for the
    common case that the previous working set is right: (status, accepted, k) with x
    written into ``x_out``.  Status as :func:`candidate`'s, and 3: K not positive
    definite, 4: D not positive (the NumPy form then decides).  The correction steps after
    a rejection are the caller's, by the two kernels (which give the same bits), from the
    Woodbury factors written into ``dinv_out``, ``qt_out`` (n, r), ``qg_out`` and the
    corrected set's k entries into ``active_out``, ``side_out`` (length ≥ stack rows +
    working set)."""
    for i in range(h_diag.shape[0]):
        if not h_diag[i] > 0.0:
            return 4, False, 0
    ok, dinv, qt, qg = _woodbury(h_rows, h_diag, g)
    if not ok:
        return 3, False, 0
    status, x, accepted, active, sides = _candidate(
        stack, flat, lower, upper, index, limit, sign, side, g, dinv, qt, qg, h_rows, h_diag,
        tol, residual_rtol, dual_rtol, stationarity_rtol)
    if status == 0:
        for i in range(x.shape[0]):
            x_out[i] = x[i]
    if status == 0 and accepted:
        return status, accepted, 0
    for i in range(dinv.shape[0]):
        dinv_out[i] = dinv[i]
        for j in range(qt.shape[1]):
            qt_out[i, j] = qt[i, j]
    for j in range(qg.shape[0]):
        qg_out[j] = qg[j]
    for i in range(active.shape[0]):
        active_out[i] = active[i]
        side_out[i] = sides[i]
    return status, accepted, active.shape[0]


def warmup() -> None:
    z = np.zeros(3)
    kkt_verdict(z, z - 1.0, z + 1.0, np.array([0], np.int64), np.zeros(1), np.ones(1),
                np.zeros(1), np.zeros(1), np.zeros(2), np.zeros(2), 1e-6, 1e-8, 1e-9, 1e-9)
    if blas.AVAILABLE:
        rng = np.random.default_rng(0)
        rows, diag, g = rng.standard_normal((2, 4)), np.ones(4), np.ones(4)
        ok, dinv, qt, qg = woodbury(rows, diag, g)
        stack = np.vstack([np.eye(4), rng.standard_normal((3, 4))])
        flat = np.concatenate([np.full(7, -1.0), np.full(7, 1.0)])
        index = np.array([4, 5], np.int64)
        candidate(stack, flat, flat[:7], flat[7:], index, index, np.zeros(2), np.ones(2), g,
                  dinv, qt, qg, rows, diag, 1e-6, 1e-8, 1e-9, 1e-9)
        warm_first(stack, flat, flat[:7], flat[7:], index, index, np.zeros(2), np.ones(2), g,
                   rows, diag, 1e-6, 1e-8, 1e-9, 1e-9, np.empty(4), np.empty(4),
                   np.empty((4, 2)), np.empty(2), np.empty(14, np.int64), np.empty(14))
