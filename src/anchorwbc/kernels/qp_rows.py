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

from anchorwbc.kernels import jit


@jit
def dynamics_rows(out: np.ndarray, m: np.ndarray, corner_jac: np.ndarray, r0: int,
                  qdd0: int, src_rows: np.ndarray, dst_cols: np.ndarray) -> None:
    """out[:, qdd0:qdd0+nv] = M[r0:r0+k];  out[:, dst_cols[j]:+c] = −J_jᵀ[r0:r0+k] per foot.

    ``corner_jac`` is the model's stacked corner Jacobians (rows of all feet); stance foot
    j's block is its rows ``src_rows[j, 0]:src_rows[j, 1]`` (c = 3 × its contact points)."""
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


def warmup() -> None:
    out = np.zeros((2, 5))
    dynamics_rows(out, np.ones((2, 2)), np.ones((3, 2)), 0, 0, np.array([[0, 3]]),
                  np.array([2]))
