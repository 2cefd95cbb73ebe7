"""Range-space solves of a working set's KKT system, for the warm start
(:mod:`anchorwbc.qp.active_set`).

For a working set W with rows A_W and limits b_W, the equality-constrained QP
min ½ xᵀHx + gᵀx s.t. A_W x = b_W has the KKT system [H A_Wᵀ; A_W 0] [x; ν] = [−g; b_W],
solved through the Schur complement S = A_W H⁻¹ A_Wᵀ:  S ν = −b_W − A_W H⁻¹ g,
x = −H⁻¹ (g + A_Wᵀ ν).  :class:`InverseHessian` applies H⁻¹ (Woodbury for the structured
Hessian H = D + RᵀR of the whole-body QP, Cholesky otherwise), :func:`stationarity` gives the
residual H x + g + A_Wᵀ ν from H itself, and :func:`refine` makes one step of iterative
refinement of the whole system on those residuals.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import lapack

from anchorwbc.qp.solver import QPProblem

_dpotrf, _dpotrs, _dtrtrs = lapack.dpotrf, lapack.dpotrs, lapack.dtrtrs


class InverseHessian:
    """Applies H⁻¹ of a problem.

    Structured H = D + RᵀR (D ≻ 0 diagonal): H⁻¹ = D⁻¹ − QᵀQ with Q = L_K⁻¹ R D⁻¹ and
    L_K the Cholesky factor of K = I + R D⁻¹ Rᵀ (r × r, Woodbury).  Dense H = L Lᵀ: H⁻¹ =
    L⁻ᵀL⁻¹."""

    def __init__(self, p: QPProblem) -> None:
        self.structured = p.structured and bool(p.h_diag.min() > 0.0)
        g = p.g
        if self.structured:
            self.dinv = 1.0 / p.h_diag
            r = p.h_rows
            rd = r * self.dinv  # R D⁻¹ (r, n)
            cap = rd.dot(r.T)
            cap.flat[:: cap.shape[0] + 1] += 1.0  # K = I + R D⁻¹ Rᵀ
            lk, info = _dpotrf(cap, lower=1)
            if info == 0:
                self.q = _dtrtrs(lk, rd, lower=1)[0]
                self.qg = self.q.dot(g)
        else:
            self.chol, info = _dpotrf(p.hessian(), lower=1)
            if info == 0:
                self.w = _dtrtrs(self.chol, g, lower=1)[0]  # L⁻¹ g
        self.ok = info == 0

    def quad(self, a: np.ndarray, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(A H⁻¹ Aᵀ, A H⁻¹ g)."""
        if self.structured:
            ad = a * self.dinv
            qa = self.q.dot(a.T)  # (r, k)
            qat = qa.T
            return ad.dot(a.T) - qat.dot(qa), ad.dot(g) - qat.dot(self.qg)
        y = self.y = _dtrtrs(self.chol, a.T, lower=1)[0]  # L⁻¹ Aᵀ
        yt = y.T
        return yt.dot(y), yt.dot(self.w)

    def inverse(self, v: np.ndarray) -> np.ndarray:
        """H⁻¹ v for any v (the refinement's solves)."""
        if self.structured:
            return self.dinv * v - self.q.T.dot(self.q.dot(v))
        return _dtrtrs(self.chol, _dtrtrs(self.chol, v, lower=1)[0], lower=1, trans=1)[0]

    def solution(self, y: np.ndarray, nu: np.ndarray) -> np.ndarray:
        """x = −H⁻¹ y for y = g + Aᵀν (after :meth:`quad` of the same A)."""
        if self.structured:
            return self.q.T.dot(self.q.dot(y)) - self.dinv * y
        return _dtrtrs(self.chol, -(self.w + self.y.dot(nu)), lower=1, trans=1)[0]


def stationarity(p: QPProblem, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The stationarity residual H x + g + Aᵀν = H x + y, with H applied as given (its
    structured factors or the dense matrix)."""
    if p.structured:
        return p.h_diag * x + p.h_rows.T.dot(p.h_rows.dot(x)) + y
    return p.H.dot(x) + y


def refine(p: QPProblem, hinv: InverseHessian, a: np.ndarray, b: np.ndarray,
           chol: np.ndarray, x: np.ndarray, y: np.ndarray, nu: np.ndarray,
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """One step of iterative refinement of the candidate (x, ν) of the working set (rows
    ``a``, limits ``b``): with r₁ = H x + g + Aᵀν and r₂ = A x − b,

        S δν = r₂ − A H⁻¹ r₁,     δx = −H⁻¹ (r₁ + Aᵀ δν),

    returns (x + δx, ν + δν, g + Aᵀ(ν + δν)), or None if the solve with S fails.
    ``chol``: the lower Cholesky factor of S = A H⁻¹ Aᵀ; ``y`` = g + Aᵀν."""
    r1 = stationarity(p, x, y)
    dnu, info = _dpotrs(chol, a.dot(x) - b - a.dot(hinv.inverse(r1)), lower=1)
    if info != 0:
        return None
    nu = nu + dnu
    return x - hinv.inverse(r1 + a.T.dot(dnu)), nu, p.g + a.T.dot(nu)
