"""DAQP's inputs from the whole-body QP's stack in one call (the cold solve's glue).

:meth:`anchorwbc.qp.solver.DaqpSolver.solve` hands DAQP only the rows of the stack
G = [I; C] with a finite limit (:func:`anchorwbc.qp.solver.finite_rows`), their limits
clipped to ±1e30, their senses, and the dense Hessian H = D + RᵀR.  Formed by NumPy that is
about 35 µs of small calls per cold solve on the 2 GHz host of 2026-12-22 (twice that in
the closed loop), against ≈ 250 µs in DAQP itself; under Table I's noise nearly every step
is a cold solve.  :func:`daqp_inputs` writes the same arrays into buffers: the same
selection, the same clipping (NaN passes through as ``np.minimum`` lets it), RᵀR by
NumPy's own ``dsyrk`` as ``@`` calls it for a matrix times its own transpose
(:func:`anchorwbc.kernels.blas.gram_t`), then D on the diagonal: bit-identical
(``tests/qp/test_daqp_rows.py``).
"""

from __future__ import annotations

import numpy as np

from anchorwbc.kernels import blas, jit

AVAILABLE = blas.AVAILABLE


@jit
def daqp_inputs(stack: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                sense_all: np.ndarray, h_rows: np.ndarray, h_diag: np.ndarray, big: float,
                rows: np.ndarray, a: np.ndarray, bu: np.ndarray, bl: np.ndarray,
                sense: np.ndarray, h: np.ndarray) -> int:
    """The k finite rows' indices, rows, clipped limits and senses into the first k entries
    of ``rows``, ``a``, ``bu``, ``bl``, ``sense``; H into ``h``; returns k."""
    size, n = stack.shape
    k = 0
    for i in range(size):
        lo, up = lower[i], upper[i]
        if np.isfinite(lo) or np.isfinite(up):
            rows[k] = i
            for j in range(n):
                a[k, j] = stack[i, j]
            bu[k] = big if up > big else up  # np.minimum(bu, big)
            bl[k] = -big if lo < -big else lo  # np.maximum(bl, -big)
            sense[k] = sense_all[i]
            k += 1
    g = blas.gram_t(h_rows)  # Rᵀ R
    for i in range(n):
        for j in range(n):
            h[i, j] = g[i, j]
        h[i, i] += h_diag[i]
    return k


def warmup() -> None:
    if not AVAILABLE:
        return
    n, size = 4, 7
    stack = np.vstack([np.eye(n), np.ones((3, n))])
    lower = np.array([-np.inf, 0.0, -np.inf, -1.0, 1.0, -np.inf, -2.0])
    daqp_inputs(stack, lower, -lower, np.zeros(size, np.int32), np.ones((2, n)), np.ones(n),
                1e30, np.empty(size, np.int64), np.empty((size, n)), np.empty(size),
                np.empty(size), np.empty(size, np.int32), np.empty((n, n)))
