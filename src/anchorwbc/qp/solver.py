"""One small interface over the QP solvers: DAQP (default, exact dual active set) and ProxQP.

A problem is  min ½ xᵀHx + gᵀx  s.t.  lb ≤ x ≤ ub,  cl ≤ C x ≤ cu, where rows with
``equality[i]`` set have cl = cu.  Infinite bounds are ±inf.  The Hessian is either dense
(``H``) or given in the *structured* form of a weighted least-squares cost,
H = diag(h_diag) + RᵀR with R = ``h_rows`` (one row per scalar residual, scaled by √(2w)),
which :mod:`anchorwbc.qp.active_set` exploits; :meth:`QPProblem.hessian` gives the dense
matrix either way.  Every solve returns a :class:`QPResult` with a status; no solver error
propagates as an exception.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from anchorwbc import kernels
from anchorwbc.kernels import daqp_inputs as _inputs_kernel

DAQP_INF = 1e30


@dataclass
class QPProblem:
    """QP data (see module docstring); arrays are owned by the caller.

    :meth:`allocate` lays the bounds and rows out as one stack, G = [I; C] with
    ``limits`` = [[lb; cl], [ub; cu]], and makes ``lb``, ``ub``, ``C``, ``cl``, ``cu``
    views of it (the layout DAQP and :mod:`anchorwbc.qp.active_set` work in);
    :meth:`stacked` returns the stack, building it for a problem made field by field."""

    H: np.ndarray | None
    g: np.ndarray
    lb: np.ndarray
    ub: np.ndarray
    C: np.ndarray
    cl: np.ndarray
    cu: np.ndarray
    equality: np.ndarray  # bool (m,)
    h_diag: np.ndarray | None = None  # structured Hessian: diag(h_diag) + h_rowsᵀ h_rows
    h_rows: np.ndarray | None = None
    G: np.ndarray | None = None  # (n + m, n) stack [I; C] when allocated
    limits: np.ndarray | None = None  # (2, n + m): rows [lb; cl] and [ub; cu]

    @classmethod
    def allocate(cls, n: int, equality: np.ndarray, num_cost_rows: int | None = None,
                 ) -> QPProblem:
        """Zeroed storage for n variables and ``len(equality)`` rows; bounds ±inf.  With
        ``num_cost_rows`` the Hessian is structured (``h_diag``, ``h_rows`` allocated),
        otherwise dense."""
        m = equality.shape[0]
        stack = np.zeros((n + m, n))
        stack[:n] = np.eye(n)
        limits = np.zeros((2, n + m))
        lower, upper = limits
        lower[:n], upper[:n] = -np.inf, np.inf
        structured = num_cost_rows is not None
        return cls(
            H=None if structured else np.zeros((n, n)), g=np.zeros(n),
            lb=lower[:n], ub=upper[:n], C=stack[n:], cl=lower[n:], cu=upper[n:],
            equality=np.asarray(equality, dtype=bool),
            h_diag=np.zeros(n) if structured else None,
            h_rows=np.zeros((num_cost_rows, n)) if structured else None,
            G=stack, limits=limits)

    @property
    def n(self) -> int:
        return self.g.shape[0]

    @property
    def structured(self) -> bool:
        return self.H is None

    def hessian(self) -> np.ndarray:
        """The dense Hessian H (formed from the structured factors when ``H`` is None)."""
        if self.H is not None:
            return self.H
        h = self.h_rows.T @ self.h_rows
        h.reshape(-1)[:: self.n + 1] += self.h_diag
        return h

    def stacked(self) -> tuple[np.ndarray, np.ndarray]:
        """(G, limits): G = [I; C] and limits = [[lb; cl], [ub; cu]] (2, n + m)."""
        if self.G is not None:
            return self.G, self.limits
        return (np.concatenate([np.eye(self.n), self.C]),
                np.array([np.concatenate([self.lb, self.cl]),
                          np.concatenate([self.ub, self.cu])]))


@dataclass(frozen=True)
class QPResult:
    """A solve's outcome.  ``duals`` (when the solver gives them) are the multipliers of the
    bounds then the rows, with Hx + g + [I; C]ᵀ duals = 0 at the optimum: positive where an
    upper bound is active, negative where a lower one is."""

    x: np.ndarray
    ok: bool
    status: str
    solve_time_us: float
    iterations: int = -1
    duals: np.ndarray | None = None


class QPSolver(Protocol):
    name: str

    def solve(self, problem: QPProblem) -> QPResult: ...


class DaqpSolver:
    """DAQP (Arnström, Bemporad, Axehill 2022): dual active-set, exact on convex QPs."""

    name = "daqp"

    def __init__(self, primal_tol: float = 1e-7, iter_limit: int = 2000) -> None:
        import daqp  # noqa: PLC0415 - import kept local so that the module loads without it

        self._daqp = daqp
        self.primal_tol = primal_tol
        self.iter_limit = iter_limit

    def solve(self, problem: QPProblem) -> QPResult:
        """Solve by ``daqp.solve`` on the finite part of the stack (see :func:`finite_rows`);
        the multipliers come back in the full layout [bounds; rows].  DAQP's inputs are
        formed by :func:`anchorwbc.kernels.daqp_inputs.daqp_inputs` where it applies."""
        n = problem.n
        stack, limits = problem.stacked()
        hessian, a, bu, bl, sense, rows = _inputs(problem, stack, limits)
        t0 = time.perf_counter()
        try:
            x, _, flag, info = self._daqp.solve(
                hessian, problem.g, a, bu, bl, sense,
                primal_tol=self.primal_tol, iter_limit=self.iter_limit,
            )
        except Exception as exc:  # a solver failure must never crash a run
            return QPResult(np.zeros(n), False, f"exception: {exc}", _us(t0))
        elapsed = _us(t0)
        ok = flag in (1, 2) and bool(np.all(np.isfinite(x)))
        info = info if isinstance(info, dict) else {}
        lam = info.get("lam")
        duals = None
        if lam is not None and np.shape(lam) == rows.shape:
            duals = np.zeros(stack.shape[0])
            duals[rows] = lam
        return QPResult(np.asarray(x), ok, f"daqp exitflag {flag}", elapsed,
                        int(info.get("iterations", -1)), duals)


def _inputs(problem: QPProblem, stack: np.ndarray,
            limits: np.ndarray) -> tuple[np.ndarray, ...]:
    """(H, the finite rows of the stack, their upper and lower limits clipped to ±1e30, their
    senses, their indices) for DAQP from the problem's ``stacked()`` (G, limits): by one
    kernel call into buffers kept on the problem
    (:func:`anchorwbc.kernels.daqp_inputs.daqp_inputs`, bit-identical) for an allocated
    structured problem, else by NumPy (fresh arrays)."""
    size = stack.shape[0]
    if (kernels.ENABLED and _inputs_kernel.AVAILABLE and problem.structured
            and problem.G is not None and problem.n > 1 and problem.h_rows.shape[0] > 1
            and problem.h_rows.flags.c_contiguous):
        buf = _daqp_buffers(problem, size)
        k = _inputs_kernel.daqp_inputs(stack, limits[0], limits[1],
                                       _equality_sense(problem, size), problem.h_rows,
                                       problem.h_diag, DAQP_INF, *buf)
        rows, a, bu, bl, sense, h = buf
        return h, a[:k], bu[:k], bl[:k], sense[:k], rows[:k]
    rows = finite_rows(limits)
    sense = _equality_sense(problem, size).take(rows)  # a fresh array
    bl, bu = limits.take(rows, axis=1)
    np.minimum(bu, DAQP_INF, out=bu)
    np.maximum(bl, -DAQP_INF, out=bl)
    return problem.hessian(), stack.take(rows, axis=0), bu, bl, sense, rows


def _daqp_buffers(problem: QPProblem, size: int) -> tuple[np.ndarray, ...]:
    """The kernel's output buffers for this problem (rewritten at every solve, DAQP may
    write into its inputs); cached on the problem."""
    buf = problem.__dict__.get("_daqp_buffers")
    n = problem.n
    if buf is None or buf[1].shape != (size, n):
        buf = (np.empty(size, np.int64), np.empty((size, n)), np.empty(size), np.empty(size),
               np.empty(size, np.int32), np.empty((n, n)))
        problem.__dict__["_daqp_buffers"] = buf
    return buf


def finite_rows(limits: np.ndarray) -> np.ndarray:
    """Indices of the stack rows [bounds; rows] with a finite lower or upper limit.

    DAQP is given only these, every one as a general row (a bound as its unit row of
    G = [I; C]), instead of all n bounds as its simple bounds plus all rows.  Unbounded
    variables (52 of the standard controller's 60 in double support) and rows left at ±inf
    (the screened constraints) can never be active, yet DAQP's setup and iterations still
    carried them.  The solution came out the same to the last bit on every recorded
    closed-loop QP (``tests/qp/test_daqp_rows.py`` checks 1e-12), and the DAQP call on the
    noisy walk's QPs takes ≈ 18 % less time (``scripts/daqp_cold_path.py``,
    docs/performance.md)."""
    lower, upper = limits
    return np.flatnonzero(np.isfinite(lower) | np.isfinite(upper))


def _equality_sense(problem: QPProblem, size: int) -> np.ndarray:
    """DAQP's sense per stack row, fixed by the problem's structure: 5 (ACTIVE | IMMUTABLE)
    on equality rows, 0 (inequality) elsewhere; cached on the problem."""
    sense = problem.__dict__.get("_daqp_sense")
    if sense is None or sense.shape[0] != size:
        sense = np.zeros(size, dtype=np.int32)
        sense[problem.n:][problem.equality] = 5
        problem.__dict__["_daqp_sense"] = sense
    return sense


class ProxqpSolver:
    """ProxQP (proxsuite, dense backend): augmented-Lagrangian interior-free solver."""

    name = "proxqp"

    def __init__(self, eps_abs: float = 1e-9, max_iter: int = 10000) -> None:
        import proxsuite  # noqa: PLC0415 - ProxQP loads only when chosen (solver: proxqp)

        self._proxsuite = proxsuite
        self.eps_abs = eps_abs
        self.max_iter = max_iter

    def solve(self, problem: QPProblem) -> QPResult:
        n = problem.n
        eq = problem.equality
        A, b = problem.C[eq], problem.cu[eq]
        Ci, lo, hi = problem.C[~eq], problem.cl[~eq], problem.cu[~eq]
        t0 = time.perf_counter()
        try:
            qp = self._proxsuite.proxqp.dense.QP(n, A.shape[0], Ci.shape[0], True)
            qp.settings.eps_abs = self.eps_abs
            qp.settings.eps_rel = 0.0
            qp.settings.max_iter = self.max_iter
            qp.settings.verbose = False
            big = 1e20
            qp.init(problem.hessian(), problem.g, A, b, Ci, np.maximum(lo, -big),
                    np.minimum(hi, big), np.maximum(problem.lb, -big), np.minimum(problem.ub, big))
            qp.solve()
        except Exception as exc:
            return QPResult(np.zeros(n), False, f"exception: {exc}", _us(t0))
        elapsed = _us(t0)
        status = qp.results.info.status
        x = np.array(qp.results.x)
        ok = status == self._proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED and bool(
            np.all(np.isfinite(x)))
        return QPResult(x, ok, f"proxqp {status.name}", elapsed, int(qp.results.info.iter))


SOLVERS: dict[str, type] = {"daqp": DaqpSolver, "proxqp": ProxqpSolver}


def make_solver(name: str) -> QPSolver:
    """A solver by name: ``"daqp"`` (default) or ``"proxqp"``."""
    try:
        return SOLVERS[name]()
    except KeyError:
        raise ValueError(f"unknown QP solver {name!r}; choose one of {sorted(SOLVERS)}") from None


def _us(t0: float) -> float:
    return (time.perf_counter() - t0) * 1e6
