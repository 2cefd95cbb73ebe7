"""Exact warm start for a sequence of similar QPs: the previous active set, verified by KKT.

Consecutive control steps solve nearly the same QP, and the set of active inequalities
(unloaded sole corners, a foot's load bound, a friction edge, a torque limit) rarely
changes between them.  :class:`ActiveSetWarmStart` remembers, per problem object, the
working set W of the previous solution (equality rows, plus the bounds and inequality rows
that were active, each with its side) and solves the equality-constrained QP

    min ½ xᵀHx + gᵀx   s.t.   A_W x = b_W

by the range-space (Schur-complement) method: with S = A_W H⁻¹ A_Wᵀ,

    S ν = −b_W − A_W H⁻¹ g,     x = −H⁻¹ (g + A_Wᵀ ν),

so that H x + g + A_Wᵀ ν = 0.  When the Hessian comes in the structured form
H = D + RᵀR of the whole-body QP (D diagonal, R the r ≈ 10-15 weighted task rows),
H⁻¹ is applied through the Woodbury identity H⁻¹ = D⁻¹ − D⁻¹Rᵀ(I + RD⁻¹Rᵀ)⁻¹RD⁻¹: an r × r
factorisation instead of an n × n one (n = 51-63).

The candidate is then **verified** against the full problem: every working row holds
(``|A_W x − b_W|`` small), stationarity holds (‖Hx + g + A_Wᵀν‖ small, recomputed), no other
bound or row is violated, and every inequality multiplier has the sign of its side (≥ 0 at
an upper bound, ≤ 0 at a lower one).  These are the KKT conditions of the full QP, which for
a strictly convex QP (H ≻ 0) characterise its unique optimum: an accepted candidate *is*
the cold solver's answer up to tolerances.  Otherwise the working set is corrected (rows
with a wrong-sign multiplier leave, violated ones enter: a primal-dual active-set step) at
most ``max_corrections`` times, and then the full problem is solved cold by the inner
solver, whose multipliers (or, without them, the rows found at their bounds) seed the next
step.  ``ActiveSetWarmStart(inner, enabled=False)`` always solves cold.

Refinement.  A candidate can be right in its working set and still fail only on accuracy:
the stationarity residual ‖Hx + g + A_Wᵀν‖∞ of the range-space solve is a rounding error
amplified by the conditioning of S (cond S ≈ 3.5e5 for the standard controller's 12 equality
rows) and lands near its tolerance 1e-9 (1 + ‖g + A_Wᵀν‖∞).  On the standard controller's
clean walk that was 207 of its 222 cold solves in 6500 steps.  Such a candidate gets one step
of iterative refinement of the KKT system (``ActiveSetWarmStart._refine``, which calls
``range_space.refine``): with the residuals r₁ = Hx + g + A_Wᵀν and r₂ = A_W x − b_W
computed from H itself,

    S δν = r₂ − A_W H⁻¹ r₁,     δx = −H⁻¹ (r₁ + A_Wᵀ δν),

and (x + δx, ν + δν) is verified again against the full problem, by the same KKT
conditions and tolerances; only if it fails is the problem solved cold.  On that walk one
step took the stationarity residual from 1.2 times its tolerance (median; 2.3 at most) to
below 4e-6 of it, all 216 refined candidates were accepted (cold solves 222 → 15), and the
refined x lies within 4.4e-11 of DAQP's cold answer (relative to 1 + ‖x‖∞; median 1.8e-11,
against 7.6e-11 and at most 4.1e-10 unrefined): ``scripts/warm_refinement.py``.

Noisy states.  Under the paper's Table I estimation noise the QP changes so much from one
step to the next (a fresh velocity error each step moves the interface terms of (8) by
≈ 100 N) that the previous working set is almost never right: the warm attempt, its
corrections and then the cold solve all ran, and the solve median went from 0.1 to 0.6 ms.
So after ``skip_after`` (16) consecutive failed warm attempts on a problem, the warm attempt
is skipped (straight to the cold solver) except on probe steps, which try it again: the
first ``probe_every`` (8) steps after the threshold, then twice, four times … as far apart,
at most ``probe_cap`` (64).  A probe that succeeds restores the warm attempts, but the run
of misses restarts ``retry`` (2) short of the threshold, not at 0: under noise one success
is followed by failures (the level-3 walk: 18 successes in 3500 steps), and 16 failed
attempts after each cost more than the successes saved.  A second success in a row (the
noise has stopped) clears the run.  A skipped attempt only changes the answer where it
would have succeeded.  Clean runs never get there: the longest run of failed attempts in the
stand and walk runs of every controller (default and ``fast`` gaits) is 5, so they are
unchanged bit for bit (with ``skip_after=3`` the standard walk's torques moved by 5e-10).
"""

from __future__ import annotations

import time

import numpy as np

from anchorwbc import kernels
from anchorwbc.kernels import active_set as _kkt
from anchorwbc.kernels import blas as _blas
from anchorwbc.qp.probing import probe_due
from anchorwbc.qp.range_space import InverseHessian, refine, stationarity
from anchorwbc.qp.solver import QPProblem, QPResult, QPSolver
from anchorwbc.qp.working_set import WorkingSet, candidate


class ActiveSetWarmStart:
    """Wraps ``inner`` with the verified active-set warm start (see the module docstring).

    Tolerances: a bound or row counts as violated beyond ``tol`` (absolute, in its own unit:
    N, N m, m/s² …); working rows must hold to ``tol`` + ``residual_rtol`` ‖b‖∞; an
    inequality multiplier of the wrong sign beyond ``dual_rtol`` (1 + ‖ν‖∞) is wrong;
    stationarity must hold to ``stationarity_rtol`` (1 + ‖g + Aᵀν‖∞)."""

    def __init__(self, inner: QPSolver, enabled: bool = True, max_corrections: int = 2,
                 tol: float = 1e-6, residual_rtol: float = 1e-8, dual_rtol: float = 1e-9,
                 stationarity_rtol: float = 1e-9, skip_after: int = 16,
                 probe_every: int = 8, probe_cap: int = 64, retry: int = 2) -> None:
        self.inner = inner
        self.name = f"{inner.name}+active-set" if enabled else inner.name
        self.enabled = enabled
        self.max_corrections = max_corrections
        self.tol, self.residual_rtol = tol, residual_rtol
        self.dual_rtol, self.stationarity_rtol = dual_rtol, stationarity_rtol
        self.skip_after, self.probe_every = skip_after, max(1, probe_every)
        self.probe_cap, self.retry = max(self.probe_every, probe_cap), max(1, retry)
        self._sets: dict[int, WorkingSet] = {}
        self._misses: dict[int, int] = {}  # consecutive failed or skipped warm attempts
        self._pending: dict[int, np.ndarray] = {}  # a cold solve's multipliers, not yet a set
        self._stacks: dict[int, tuple] = {}  # a problem's stack and limit views (_views)
        self._scratch: dict[int, tuple] = {}  # warm_first's scratch outputs (_work)
        # counters: solves accepted from the previous set, after corrections, and cold
        # (of which ``skipped`` without a warm attempt, see the module docstring); a solve
        # accepted after refinement counts in ``refined`` as well as in the first two
        self.warm_hits = 0
        self.corrected = 0
        self.cold_solves = 0
        self.skipped = 0
        self.refined = 0  # accepted after one refinement step (module docstring)

    def reset(self) -> None:
        self._sets.clear()
        self._stacks.clear()
        self._scratch.clear()
        self._misses.clear()
        self._pending.clear()

    def _attempt(self, key: int) -> bool:
        """Whether to try the warm start on this problem now (see the module docstring)."""
        return probe_due(self._misses.get(key, 0) - self.skip_after, self.probe_every,
                         self.probe_cap)

    def _hit(self, key: int) -> None:
        """A warm attempt succeeded: clear the run of misses, or, after a probe (the run was
        past the threshold), restart it ``retry`` short of the threshold."""
        misses = self._misses.get(key, 0)
        self._misses[key] = self.skip_after - self.retry if misses >= self.skip_after else 0

    def solve(self, problem: QPProblem) -> QPResult:
        if not self.enabled:
            return self.inner.solve(problem)
        t0 = time.perf_counter()
        key = id(problem)
        if key in self._sets or key in self._pending:
            if self._attempt(key):
                x = self._warm(problem, self._working_set(problem, key))
                if x is not None:
                    self._hit(key)
                    return QPResult(x, True, "optimal (verified warm start)", _us(t0))
            else:
                self.skipped += 1
            self._misses[key] = self._misses.get(key, 0) + 1
        self.cold_solves += 1
        result = self.inner.solve(problem)
        if result.ok:
            n_all = problem.n + problem.C.shape[0]
            if result.duals is not None and result.duals.shape[0] == n_all:
                # the set follows from the multipliers and the problem's fixed structure
                # alone, so it is formed when next needed (skipped steps never need it)
                self._pending[key] = result.duals
                self._sets.pop(key, None)
            else:
                self._sets[key] = self._working_set_of(problem, result)
                self._pending.pop(key, None)
        return QPResult(result.x, result.ok, result.status, _us(t0), result.iterations,
                        result.duals)

    def _working_set(self, p: QPProblem, key: int) -> WorkingSet:
        """The problem's working set (formed from a cold solve's multipliers if pending)."""
        duals = self._pending.pop(key, None)
        if duals is not None:
            self._sets[key] = self._working_set_of(p, QPResult(p.g, True, "", 0.0,
                                                                duals=duals))
        return self._sets[key]

    # -- warm path ------------------------------------------------------------------------
    def _warm(self, p: QPProblem, ws: WorkingSet) -> np.ndarray | None:
        if kernels.ENABLED and _kernel_fits(p, ws):
            return self._warm_compiled(p, ws)
        return self._warm_numpy(p, ws)

    def _warm_numpy(self, p: QPProblem, ws: WorkingSet) -> np.ndarray | None:
        """The warm path in NumPy (the reference form of the compiled one)."""
        hinv = InverseHessian(p)
        if not hinv.ok:
            return None
        stack, limits = p.stacked()
        flat = limits.reshape(-1)
        size = stack.shape[0]
        g = p.g
        for k in range(self.max_corrections + 1):
            b = flat[ws.limit]
            if not np.isfinite(b).all():  # a bound that was active has become infinite
                ws = ws.without(~np.isfinite(b), size)
                b = flat[ws.limit]
            cand = candidate(hinv, stack, g, ws, b)
            if cand is None:
                return None
            a, chol, x, y, nu = cand
            verdict = self._verify(p, stack, limits, x, y, b, nu, ws)
            if verdict is not None and verdict.same_as(ws):
                # right set, not accurate enough: refine once, else solve cold
                x = self._refine(p, hinv, a, b, chol, x, y, nu, ws)
                if x is None:
                    return None
                self.refined += 1
            elif verdict is not None:
                ws = verdict
                continue
            return self._accept(p, ws, k, x)
        return None

    def _accept(self, p: QPProblem, ws: WorkingSet, k: int, x: np.ndarray) -> np.ndarray:
        """Keep ``ws`` as the problem's working set and count the solve (warm hit at the
        first attempt, corrected after ``k`` > 0 corrections); returns ``x``."""
        self._sets[id(p)] = ws
        if k == 0:
            self.warm_hits += 1
        else:
            self.corrected += 1
        return x

    def _refine(self, p: QPProblem, hinv: InverseHessian, a: np.ndarray, b: np.ndarray,
                chol: np.ndarray, x: np.ndarray, y: np.ndarray, nu: np.ndarray,
                ws: WorkingSet) -> np.ndarray | None:
        """One step of iterative refinement of the candidate (x, ν) on the working set
        (module docstring): the refined x when it passes the KKT verification, else None.
        ``chol``: the lower Cholesky factor of S = A_W H⁻¹ A_Wᵀ from the candidate's solve;
        ``y`` = g + A_Wᵀ ν."""
        step = refine(p, hinv, a, b, chol, x, y, nu)
        if step is None:
            return None
        x, nu, y = step
        stack, limits = p.stacked()
        return x if self._verify(p, stack, limits, x, y, b, nu, ws) is None else None

    def _candidate_refined(self, p: QPProblem, ws: WorkingSet) -> np.ndarray | None:
        """The NumPy candidate of one working set, refined once and verified (the compiled
        path's fallback when its own candidate failed only on accuracy); None if it fails."""
        hinv = InverseHessian(p)
        if not hinv.ok:
            return None
        stack, limits = p.stacked()
        b = limits.reshape(-1)[ws.limit]
        if not np.isfinite(b).all():
            return None
        cand = candidate(hinv, stack, p.g, ws, b)
        if cand is None:
            return None
        a, chol, x, y, nu = cand
        return self._refine(p, hinv, a, b, chol, x, y, nu, ws)

    def _warm_compiled(self, p: QPProblem, ws: WorkingSet) -> np.ndarray | None:
        """:meth:`_warm` for the structured Hessian by the kernels (bit-identical): first
        :func:`~anchorwbc.kernels.active_set.warm_first`, the common case of the previous
        working set accepted in one call; otherwise (D not positive: the NumPy form)
        :meth:`_warm_corrected`."""
        stack, flat, lower, upper = self._views(p)
        x = np.empty(p.n)
        work = self._work(p, stack.shape[0])
        status, accepted, k = _kkt.warm_first(
            stack, flat, lower, upper, ws.index, ws.limit, ws.sign, ws.side, p.g, p.h_rows,
            p.h_diag, self.tol, self.residual_rtol, self.dual_rtol, self.stationarity_rtol, x,
            *work)
        if status == 0 and accepted:
            return self._accept(p, ws, 0, x)
        if status == 3:  # K = I + R D⁻¹ Rᵀ not positive definite
            return None
        if status == 4:  # D not positive: the NumPy form (as _kernel_fits would say)
            return self._warm_numpy(p, ws)
        dinv, qt, qg, active, side = work
        return self._warm_corrected(p, ws, (dinv, qt, qg),
                                    (status, x, accepted, active[:k], side[:k]))

    def _work(self, p: QPProblem, size: int) -> tuple[np.ndarray, ...]:
        """Scratch outputs of :func:`~anchorwbc.kernels.active_set.warm_first` for this
        problem and its number of cost rows (used within one solve only)."""
        n, r = p.n, p.h_rows.shape[0]
        work = self._scratch.get(id(p))
        if work is None or work[1].shape != (n, r) or work[3].shape[0] < 2 * size:
            work = self._scratch[id(p)] = (np.empty(n), np.empty((n, r)), np.empty(r),
                                           np.empty(2 * size, np.int64), np.empty(2 * size))
        return work

    def _views(self, p: QPProblem) -> tuple[np.ndarray, ...]:
        """(G, flat limits, lower, upper) of an allocated problem, kept while it keeps its
        arrays."""
        views = self._stacks.get(id(p))
        if views is None or views[0] is not p.G or views[1] is not p.limits:
            lower, upper = p.limits
            views = self._stacks[id(p)] = (p.G, p.limits, p.limits.reshape(-1), lower, upper)
        return views[0], views[2], views[3], views[4]

    def _warm_corrected(self, p: QPProblem, ws: WorkingSet, factors: tuple | None = None,
                        first: tuple | None = None) -> np.ndarray | None:
        """The compiled warm path with corrections of the working set, by the kernels
        :func:`~anchorwbc.kernels.active_set.woodbury` and
        :func:`~anchorwbc.kernels.active_set.candidate` (bit-identical); ``factors`` and
        ``first``: the Woodbury factors and the first candidate's outcome when
        :func:`~anchorwbc.kernels.active_set.warm_first` computed them already."""
        if factors is None:
            ok, dinv, qt, qg = _kkt.woodbury(p.h_rows, p.h_diag, p.g)
            if not ok:
                return None
        else:
            dinv, qt, qg = factors
        stack, flat, lower, upper = self._views(p)
        size = stack.shape[0]
        tols = (self.tol, self.residual_rtol, self.dual_rtol, self.stationarity_rtol)
        for k in range(self.max_corrections + 1):
            for _ in range(2):
                if first is not None:
                    (status, x, accepted, active, side), first = first, None
                else:
                    status, x, accepted, active, side = _kkt.candidate(
                        stack, flat, lower, upper, ws.index, ws.limit, ws.sign, ws.side,
                        p.g, dinv, qt, qg, p.h_rows, p.h_diag, *tols)
                if status != 2:
                    break
                # a bound that was active has become infinite
                ws = ws.without(~np.isfinite(flat[ws.limit]), size)
            if status != 0:
                return None
            if accepted:
                return self._accept(p, ws, k, x)
            if not np.all(np.isfinite(x)):
                verdict = WorkingSet(self._equalities(p), np.zeros(0, np.intp), np.zeros(0),
                                      size)
            else:
                verdict = WorkingSet(ws.index[:ws.neq], active, side, size)
            if verdict.same_as(ws):  # right set, not accurate enough: refine once
                x = self._candidate_refined(p, ws)
                if x is None:
                    return None
                self.refined += 1
                return self._accept(p, ws, k, x)
            ws = verdict
        return None

    def _verify(self, p: QPProblem, stack: np.ndarray, limits: np.ndarray, x: np.ndarray,
                y: np.ndarray, b: np.ndarray, nu: np.ndarray,
                ws: WorkingSet) -> WorkingSet | None:
        """None when (x, ν) satisfies the KKT conditions of the full problem (within the
        tolerances); otherwise the corrected working set (the same set when only the
        accuracy failed): one primal-dual active-set step, inequalities whose multiplier
        has the wrong sign leave the set, violated bounds and rows enter it.  The element-wise
        checks are :func:`anchorwbc.kernels.active_set.kkt_verdict` (or its NumPy form)."""
        z = stack.dot(x)
        lower, upper = limits
        stat = stationarity(p, x, y)
        verdict = _kkt.kkt_verdict if kernels.ENABLED else _kkt.kkt_verdict_numpy
        ok, active, side = verdict(z, lower, upper, ws.index, ws.sign, ws.side, nu, b, stat,
                                   y, self.tol, self.residual_rtol, self.dual_rtol,
                                   self.stationarity_rtol)
        if ok:
            return None
        size = stack.shape[0]
        if not np.all(np.isfinite(x)):
            return WorkingSet(self._equalities(p), np.zeros(0, np.intp), np.zeros(0), size)
        neq = ws.index.shape[0] - int(np.count_nonzero(ws.sign))
        return WorkingSet(ws.index[:neq], active, side, size)

    # -- seeding from a cold solve --------------------------------------------------------
    @staticmethod
    def _equalities(p: QPProblem) -> np.ndarray:
        return p.n + np.flatnonzero(p.equality)

    def _working_set_of(self, p: QPProblem, result: QPResult) -> WorkingSet:
        """Active bounds and rows of a cold solution: from the multipliers when the solver
        gives them, else the bounds and rows found at a finite limit."""
        n = p.n
        stack, (lower, upper) = p.stacked()
        free = np.ones(stack.shape[0], bool)
        free[n:][p.equality] = False
        if result.duals is not None and result.duals.shape[0] == stack.shape[0]:
            side = np.sign(result.duals)
        else:
            z, tol = stack @ result.x, self.tol
            side = np.where(np.isfinite(upper) & (upper - z <= tol), 1.0,
                            np.where(np.isfinite(lower) & (z - lower <= tol), -1.0, 0.0))
        active = np.flatnonzero(free & (side != 0.0))
        return WorkingSet(self._equalities(p), active, side[active], stack.shape[0])


def _kernel_fits(p: QPProblem, ws: WorkingSet) -> bool:
    """Whether the compiled warm path applies: structured H with D ≻ 0 and C-ordered data,
    and every dimension > 1 (NumPy's products take other BLAS paths for a row or a column;
    the working set always keeps its equality rows, so its size stays ≥ their count)."""
    rows = p.h_rows
    return (_blas.AVAILABLE and p.structured and rows.ndim == 2 and rows.shape[0] > 1
            and p.n > 1 and rows.flags.c_contiguous and p.G is not None
            and ws.neq > 1)  # D ≻ 0: checked by warm_first (status 4)


def _us(t0: float) -> float:
    return (time.perf_counter() - t0) * 1e6
