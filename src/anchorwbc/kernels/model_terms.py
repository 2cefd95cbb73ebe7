"""The nominal model's NumPy stage after MuJoCo's, in one call (issue #24: the glue).

:meth:`anchorwbc.model.NominalModel.update` runs MuJoCo's stages and then forms, from their
outputs, the stacked J v and J̇ v of its frames, the centroidal rows [J; A_ang] = C M[0:6]
and the momenta [J v; A_ang v], τ_g = m g J[2], D v, the contact points' world offsets
o_j = R c_j and the stacked corner Jacobians [I, −skew(o_j)] J_sole (the module docstring
of :mod:`anchorwbc.model` says why each holds).  That is eleven small NumPy calls, about
29 µs on the 2 GHz host of 2026-12-22 for about 3 µs of arithmetic.  :func:`model_tail`
makes the same calls to NumPy's BLAS with the same operands (:mod:`anchorwbc.kernels.blas`)
and the same element-wise operations: bit-identical (``tests/test_model.py``).
"""

from __future__ import annotations

import numpy as np

from anchorwbc.kernels import blas, jit

AVAILABLE = blas.AVAILABLE


@jit
def model_tail(v: np.ndarray, kin: np.ndarray, kin_v: np.ndarray, com: np.ndarray,
               root_pos: np.ndarray, root_xmat: np.ndarray, r_rot: np.ndarray,
               cmap_select: np.ndarray, cmap: np.ndarray, m_base: np.ndarray,
               centroidal: np.ndarray, momenta: np.ndarray, mg: float, tau_g: np.ndarray,
               damping_diag: np.ndarray, damping: np.ndarray, corners_0: np.ndarray,
               rot_0: np.ndarray, corners_1: np.ndarray, rot_1: np.ndarray,
               offsets: np.ndarray, corner_map: np.ndarray, cm_idx: np.ndarray,
               cm_src: np.ndarray, cm_sign: np.ndarray, sole_jacs: np.ndarray,
               corner_jac: np.ndarray) -> None:
    """The outputs of the NumPy stage of ``NominalModel.update``, in place (module
    docstring); ``cmap``'s lower rows [−skew(r) | R] are rewritten from r = com − o and R
    (``r_rot`` = [r; vec(R)]), the two feet's corners (n, 3) with their sole rotations
    give ``offsets`` (2n, 3)."""
    _copy(blas.mv(kin, v), kin_v)  # every frame's J v and J̇ v
    for i in range(3):
        r_rot[i] = com[i] - root_pos[i]
    for i in range(9):
        r_rot[3 + i] = root_xmat[i]
    lower = blas.mv(cmap_select, r_rot)  # vec([−skew(r) | R])
    for i in range(3):
        for j in range(6):
            cmap[3 + i, j] = lower[6 * i + j]
    cent = blas.mm(cmap, False, m_base, False)  # [J; A_ang] = C M[0:6]
    for i in range(6):
        for j in range(cent.shape[1]):
            centroidal[i, j] = cent[i, j]
    _copy(blas.mv(centroidal, v), momenta)
    for j in range(tau_g.shape[0]):
        tau_g[j] = centroidal[2, j] * mg
        damping[j] = damping_diag[j] * v[j]
    n = corners_0.shape[0]
    for k in range(2):
        corners, rot = (corners_0, rot_0) if k == 0 else (corners_1, rot_1)
        o = blas.mm(corners, False, rot, True)  # c_j Rᵀ: the offsets o_j = R c_j as rows
        for i in range(n):
            for j in range(3):
                offsets[n * k + i, j] = o[i, j]
    flat_map = corner_map.reshape(-1)
    flat_offsets = offsets.reshape(-1)
    for i in range(cm_idx.shape[0]):
        flat_map[cm_idx[i]] = cm_sign[i] * flat_offsets[cm_src[i]]
    _copy2(blas.mm(corner_map, False, sole_jacs, False), corner_jac)


@jit
def _copy(src: np.ndarray, dst: np.ndarray) -> None:
    for i in range(src.shape[0]):
        dst[i] = src[i]


@jit
def _copy2(src: np.ndarray, dst: np.ndarray) -> None:
    for i in range(src.shape[0]):
        for j in range(src.shape[1]):
            dst[i, j] = src[i, j]


def warmup() -> None:
    if not AVAILABLE:
        return
    nv, e = 8, np.eye(3)
    model_tail(np.ones(nv), np.ones((36, nv)), np.zeros(36), np.ones(3), np.zeros(3),
               e.reshape(9), np.zeros(12), np.ones((18, 12)), np.ones((6, 6)),
               np.ones((6, nv)), np.zeros((6, nv)), np.zeros(6), 1.0, np.zeros(nv),
               np.ones(nv), np.zeros(nv), np.ones((4, 3)), e, np.ones((4, 3)), e,
               np.zeros((8, 3)), np.zeros((24, 12)), np.array([1, 2]), np.array([0, 1]),
               np.ones(2), np.ones((12, nv)), np.zeros((24, nv)))
