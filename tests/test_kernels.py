"""The numba kernels (anchorwbc.kernels) against their NumPy reference forms.

Each kernel is compared with its NumPy form on data of the recorded walk (``recorded``
fixture) and on synthetic data with other sizes (e.g. 8 contact points per foot); the
whole controller step with the kernels on and off must give the same solution.  The
kernels are exact re-orderings of element-wise work, so the comparisons hold to 1e-12
relative (they are in fact bit-identical)."""

from __future__ import annotations

import numpy as np
import pytest

from anchorwbc import kernels
from anchorwbc.kernels import active_set as kkt
from anchorwbc.kernels import qp_rows

RTOL = 1e-12


def _close(a: np.ndarray, b: np.ndarray) -> bool:
    """a = b to RTOL relative to max(1, ‖b‖∞) over the finite entries; infinite ones equal."""
    if a.shape != b.shape:
        return False
    finite = np.isfinite(b)
    if not np.array_equal(a[~finite], b[~finite]):
        return False
    scale = max(1.0, float(np.abs(b[finite]).max())) if finite.any() else 1.0
    return bool(np.all(np.abs(a[finite] - b[finite]) <= RTOL * scale))


@pytest.mark.parametrize("points", [4, 8])
def test_dynamics_rows_synthetic(points):
    rng = np.random.default_rng(points)
    nv, nfeet = 11, 2
    m = rng.standard_normal((nv, nv))
    jac = rng.standard_normal((3 * points * nfeet, nv))
    src = np.array([[3 * points, 6 * points], [0, 3 * points]])  # feet in either order
    n = nv + 3 * points * nfeet + 3
    dst = np.array([nv, nv + 3 * points])
    for r0, k in ((0, 6), (6, nv - 6)):
        a, b = np.zeros((k, n)), np.zeros((k, n))
        qp_rows.dynamics_rows(a, m, jac, r0, 0, src, dst)
        qp_rows.dynamics_rows_numpy(b, m, jac, r0, 0, src, dst)
        assert _close(a, b)
        assert np.array_equal(a[:, :nv], m[r0:r0 + k])


def _kkt_case(rng, size=30, k=8, neq=3):
    z = rng.standard_normal(size)
    lower, upper = z - rng.uniform(-0.01, 1.0, size), z + rng.uniform(-0.01, 1.0, size)
    lower[rng.random(size) < 0.3] = -np.inf
    upper[rng.random(size) < 0.3] = np.inf
    index = np.sort(rng.choice(size, k, replace=False))
    index = np.concatenate([index[:neq], index[neq:]])
    side = np.where(rng.random(k) < 0.5, 1.0, -1.0)
    side[:neq] = 1.0
    sign = side.copy()
    sign[:neq] = 0.0
    nu = rng.standard_normal(k) * rng.choice([1e-12, 1.0], k)
    b = z[index] + rng.choice([0.0, 1e-9, 1e-3], k)
    stat = rng.standard_normal(12) * rng.choice([1e-13, 1e-3])
    y = rng.standard_normal(12)
    return z, lower, upper, index, sign, side, nu, b, stat, y


def test_kkt_verdict_random():
    rng = np.random.default_rng(7)
    accepted = 0
    for _ in range(400):
        case = _kkt_case(rng)
        for tol in (1e-6, 0.5):
            a = kkt.kkt_verdict(*case, tol, 1e-8, 1e-9, 1e-9)
            b = kkt.kkt_verdict_numpy(*case, tol, 1e-8, 1e-9, 1e-9)
            assert a[0] == b[0]
            assert np.array_equal(a[1], b[1]) and np.array_equal(a[2], b[2])
            accepted += a[0]
    assert 0 < accepted < 800  # both verdicts were exercised


def test_kkt_verdict_nan_rejects():
    rng = np.random.default_rng(1)
    case = list(_kkt_case(rng))
    case[8] = np.zeros_like(case[8])
    case[0][0] = np.nan
    assert not kkt.kkt_verdict(*case, 1e9, 1.0, 1.0, 1.0)[0]
    assert not kkt.kkt_verdict_numpy(*case, 1e9, 1.0, 1.0, 1.0)[0]


@pytest.mark.parametrize("name", ["proposed", "standard"])
def test_controller_step_kernels_equal_numpy(recorded, name, monkeypatch):
    """The whole step (QP rows by the kernels, warm start's verdicts) on recorded states:
    kernels on and off give the same QP and solution."""
    from anchorwbc.config import walk_tree
    from anchorwbc.scenarios.walk import build_walk

    if not kernels.HAVE_NUMBA:
        pytest.skip("numba not installed")
    outs = {}
    for mode in (True, False):
        monkeypatch.setattr(kernels, "ENABLED", mode)
        _, ctrl, *_ = build_walk(walk_tree(controller=name))
        q, v, t, *_ = recorded[0]
        ctrl.reset(q, v, t)
        rows = []
        for q, v, t, ref, _x2 in recorded[::3]:
            out = ctrl.step(q, v, t, ref)
            qp = ctrl.qp_for(ref.stance)
            p = qp.problem
            logged = [np.atleast_1d(np.asarray(out.log[k], dtype=float))
                      for k in sorted(out.log)]  # certificates, the CoM's accelerations
            rows.append((out.tau.copy(), out.qdd.copy(), p.C.copy(), p.g.copy(),
                         p.h_rows.copy(), p.limits.copy(), *logged))
        outs[mode] = rows
    for a, b in zip(outs[True], outs[False], strict=True):
        for x, y in zip(a, b, strict=True):
            assert _close(x, y)


def test_com_terms_equal_numpy():
    """(22)'s ẍ_des and Newton's ẍ_com against the standard controller's NumPy form, bit for
    bit: random data, no stance (no forces) and a first force of −0."""
    from anchorwbc.kernels import com_terms
    from anchorwbc.model import GRAVITY

    rng = np.random.default_rng(22)
    for k in (0, 1, 4, 8, 16):
        for _ in range(200):
            a, v, p, vel, com = (rng.standard_normal(3) * rng.uniform(0.1, 10.0)
                                 for _ in range(5))
            kv, kp = rng.uniform(1.0, 50.0), rng.uniform(10.0, 500.0)
            out = np.empty(3)
            assert com_terms.com_acc_des(a, v, p, vel, com, kv, kp, out)
            assert np.array_equal(out, a + kv * (v - vel) + kp * (p - com))
            f = rng.standard_normal(3 * k) * 300.0
            f[0:3 * k:3] = -0.0  # every x component −0: the sum is +0
            mass = rng.uniform(20.0, 150.0)
            com_terms.com_acceleration(f, mass, GRAVITY, out)
            ref = f.reshape(-1, 3).sum(axis=0) / mass - np.array([0.0, 0.0, GRAVITY])
            assert np.array_equal(out, ref) and np.array_equal(np.signbit(out), np.signbit(ref))
    assert not com_terms.com_acc_des(np.zeros(2), v, p, vel, com, 1.0, 1.0, out)


def test_standard_reference_of_the_wrong_size_is_numpys_error(recorded):
    """A 2-vector in the reference is not read past its end by the kernel: the NumPy form
    runs and raises its broadcasting error."""
    import dataclasses

    from anchorwbc.config import walk_tree
    from anchorwbc.scenarios.walk import build_walk

    _, ctrl, *_ = build_walk(walk_tree(controller="standard"))
    q, v, t, ref, _x2 = recorded[0]
    ctrl.reset(q, v, t)
    ctrl.model.update(q, v)
    for bad in (np.zeros(2), np.zeros((2, 2))):
        with pytest.raises(ValueError):
            ctrl.prepare(dataclasses.replace(ref, p_lip=bad))


def test_warmup_compiles_every_kernel():
    assert kernels.warmup() >= 0.0


def test_woodbury_equals_numpy():
    """The compiled Woodbury factor (NumPy's BLAS and SciPy's LAPACK called from the kernel,
    :mod:`anchorwbc.kernels.blas`) against the NumPy form's factor."""
    from anchorwbc.kernels import blas
    from anchorwbc.qp.range_space import InverseHessian
    from anchorwbc.qp.solver import QPProblem

    if not blas.AVAILABLE:
        pytest.skip("NumPy's bundled OpenBLAS not found")
    rng = np.random.default_rng(0)
    for r, n in ((13, 63), (6, 51), (2, 5)):
        p = QPProblem.allocate(n, np.zeros(0, bool), num_cost_rows=r)
        p.h_rows = rng.standard_normal((r, n))
        p.h_diag[:] = rng.uniform(0.1, 2.0, n)
        p.g[:] = rng.standard_normal(n)
        ok, dinv, qt, qg = kkt.woodbury(p.h_rows, p.h_diag, p.g)
        ref = InverseHessian(p)
        assert ok and ref.ok
        assert _close(dinv, ref.dinv) and _close(qt.T, ref.q) and _close(qg, ref.qg)


def _random_qp(rng, n: int, m_eq: int, m_in: int, r: int):
    """A structured QP with random D (0.5-2) and rows C, m_eq equalities first."""
    from anchorwbc.qp.solver import QPProblem

    equality = np.r_[np.ones(m_eq, bool), np.zeros(m_in, bool)]
    p = QPProblem.allocate(n, equality, num_cost_rows=r)
    p.h_diag[:] = rng.uniform(0.5, 2.0, n)
    p.C[:] = rng.standard_normal((m_eq + m_in, n))
    return p


def _kernels_on_and_off(monkeypatch, run) -> dict:
    """``run()`` with the kernels on, then off."""
    out = {}
    for mode in (True, False):
        monkeypatch.setattr(kernels, "ENABLED", mode)
        out[mode] = run()
    return out


def _limit_rows(p, x0: np.ndarray, m_eq: int, margin: float) -> None:
    """Equalities through x0, the other rows bounded above ``margin`` beyond x0's values."""
    c0 = p.C @ x0
    p.cl[:m_eq] = p.cu[:m_eq] = c0[:m_eq]
    p.cl[m_eq:], p.cu[m_eq:] = -np.inf, c0[m_eq:] + margin


def test_warm_start_compiled_equals_numpy(monkeypatch):
    """The compiled warm path and the NumPy one answer a sequence of nearby QPs alike."""
    from anchorwbc.qp.active_set import ActiveSetWarmStart
    from anchorwbc.qp.solver import DaqpSolver

    n, m_eq, m_in, r = 14, 3, 12, 4

    def run():
        rng = np.random.default_rng(11)
        p = _random_qp(rng, n, m_eq, m_in, r)
        x0 = rng.standard_normal(n)
        solver, out = ActiveSetWarmStart(DaqpSolver()), []
        rows0, g0 = rng.standard_normal((r, n)), rng.standard_normal(n)
        for _ in range(40):  # nearby problems, like consecutive control steps
            p.h_rows = rows0 + 0.02 * rng.standard_normal((r, n))
            p.g[:] = g0 + 0.02 * rng.standard_normal(n)
            _limit_rows(p, x0, m_eq, 0.1)
            p.lb[:] = x0 - 0.5
            out.append(solver.solve(p).x.copy())
        return out, solver.warm_hits, solver.corrected, solver.cold_solves

    results = _kernels_on_and_off(monkeypatch, run)
    assert results[True][1:] == results[False][1:] and results[True][1] > 10
    for a, b in zip(results[True][0], results[False][0], strict=True):
        assert _close(a, b)


@pytest.mark.parametrize("zero_diag", [False, True])
def test_warm_first_call_equals_the_two_kernels(monkeypatch, zero_diag):
    """The one-call warm path (``warm_first``) answers as the NumPy form, also when a zero
    in D sends it to the NumPy form (status 4) and when the first candidate is rejected
    (a bound moved: the corrections run on the two kernels)."""
    from anchorwbc.qp.active_set import ActiveSetWarmStart
    from anchorwbc.qp.solver import DaqpSolver

    n, m_eq, m_in, r = 12, 3, 10, 5

    def run():
        rng = np.random.default_rng(5)
        p = _random_qp(rng, n, m_eq, m_in, r)
        if zero_diag:
            p.h_diag[3] = 0.0  # H = D + RᵀR stays positive definite through R
        p.h_rows = rng.standard_normal((r, n))
        solver, out = ActiveSetWarmStart(DaqpSolver()), []
        for k in range(30):
            p.g[:] = rng.standard_normal(n) * (3.0 if k % 7 == 6 else 0.01) + 1.0
            _limit_rows(p, np.ones(n), m_eq, 0.05)
            out.append(solver.solve(p).x.copy())
        return out, solver.warm_hits, solver.corrected, solver.cold_solves

    results = _kernels_on_and_off(monkeypatch, run)
    assert results[True][1:] == results[False][1:]
    assert results[True][1] > 5 and results[True][2] + results[True][3] > 1
    for a, b in zip(results[True][0], results[False][0], strict=True):
        assert _close(a, b)


@pytest.mark.parametrize("points", [4, 8])
def test_contact_moment_rows_equal_skew_row(points):
    from anchorwbc.kernels import tasks
    from anchorwbc.model import skew_row

    rng = np.random.default_rng(points)
    offsets = rng.standard_normal((2 * points, 3))
    foot_pos, com = rng.standard_normal((2, 3)), rng.standard_normal(3)
    rows = np.array([[points, 2 * points], [0, points]])  # stance order: right, left
    arms = np.concatenate([offsets[points:] + (foot_pos[0] - com),
                           offsets[:points] + (foot_pos[1] - com)])
    assert _close(tasks.contact_moment_rows(offsets, rows, foot_pos, com), skew_row(arms))


def test_task_accelerations_equal_numpy():
    from scipy.spatial.transform import Rotation

    from anchorwbc.kernels import tasks
    from anchorwbc.qp.tasks.orientation import rotation_error

    rng = np.random.default_rng(5)
    for _ in range(50):
        r_des, r = (Rotation.random(random_state=rng).as_matrix() for _ in range(2))
        w, jd = rng.standard_normal(3), rng.standard_normal(3)
        ref = 100.0 * rotation_error(r_des, r) - (20.0 * w + jd)
        assert _close(tasks.orientation_acceleration(r_des, r, w, jd, 100.0, 20.0), ref)


@pytest.mark.parametrize("formulation", ["reduced", "full"])
def test_certificate_kernels_equal_numpy(recorded, monkeypatch, formulation):
    """The proposed controller's certificate products and (18) residual, kernels on and off,
    on the recorded walk: every logged certificate is the same (the full formulation forms
    its power and residual with τ0 in NumPy, the products by the kernel)."""
    from anchorwbc.config import walk_tree
    from anchorwbc.controllers.proposed import ProposedConfig
    from anchorwbc.scenarios.walk import build_walk

    keys = ("V", "H", "output_error", "p_null", "p_int", "supply", "ot",
            "interface_residual")
    logs = {}
    for mode in (True, False):
        monkeypatch.setattr(kernels, "ENABLED", mode)
        config = ProposedConfig(formulation=formulation)
        _, ctrl, *_ = build_walk(walk_tree(controller="proposed", controller_config=config))
        assert ctrl._full == (formulation == "full")
        q, v, t, *_ = recorded[0]
        ctrl.reset(q, v, t)
        rows = []
        for q, v, t, ref, _x2 in recorded[::3]:
            log = ctrl.step(q, v, t, ref).log
            rows.append(np.array([log[k] for k in keys]))
        logs[mode] = np.array(rows)
        from anchorwbc.kernels import certificates

        assert ctrl._compiled == (mode and certificates.AVAILABLE)
    assert _close(logs[True], logs[False])


@pytest.fixture(scope="module")
def recorded_problems(recorded):
    """(problem copy, working set) at the recorded states of the proposed walk: the QPs and
    warm-start sets the kernels see in the closed loop (rule (a) on recorded states)."""
    from anchorwbc.config import walk_tree
    from anchorwbc.scenarios.walk import build_walk

    _, ctrl, *_ = build_walk(walk_tree(controller="proposed"))
    q, v, t, *_ = recorded[0]
    ctrl.reset(q, v, t)
    out = []
    for q, v, t, ref, _x2 in recorded:
        ctrl.step(q, v, t, ref)
        p = ctrl.qp_for(ref.stance).problem
        key = id(p)
        if key in ctrl.solver._sets or key in ctrl.solver._pending:
            ws = ctrl.solver._working_set(p, key)
            copy = type(p).allocate(p.n, p.equality.copy(), num_cost_rows=0)
            copy.G[:], copy.limits[:] = p.G, p.limits
            copy.g[:], copy.h_diag, copy.h_rows = p.g, p.h_diag.copy(), p.h_rows.copy()
            copy.H = None
            out.append((copy, ws))
    assert len(out) > 100
    return out


def test_warm_start_kernels_equal_numpy_on_recorded_qps(recorded_problems):
    """woodbury and candidate (the whole range-space solve and KKT verdict) against the
    NumPy form (InverseHessian, Schur system by LAPACK, kkt_verdict_numpy) on the QPs of
    the recorded walk: 1e-12 relative."""
    from scipy.linalg import lapack

    from anchorwbc.kernels import blas
    from anchorwbc.qp.range_space import InverseHessian

    if not blas.AVAILABLE:
        pytest.skip("NumPy's bundled OpenBLAS not found")
    tols = (1e-6, 1e-8, 1e-9, 1e-9)
    for p, ws in recorded_problems:
        ok, dinv, qt, qg = kkt.woodbury(p.h_rows, p.h_diag, p.g)
        ref = InverseHessian(p)
        assert ok and ref.ok
        assert _close(qt.T, ref.q) and _close(qg, ref.qg) and _close(dinv, ref.dinv)
        stack, limits = p.stacked()
        flat = limits.reshape(-1)
        status, x, accepted, active, side = kkt.candidate(
            stack, flat, limits[0], limits[1], ws.index, ws.limit, ws.sign, ws.side, p.g,
            dinv, qt, qg, p.h_rows, p.h_diag, *tols)
        b = flat[ws.limit]
        a = stack[ws.index]
        s, ahg = ref.quad(a, p.g)
        _, nu, info = lapack.dposv(s, -b - ahg, lower=1)
        assert status == 0 and info == 0
        y = p.g + a.T.dot(nu)
        x_ref = ref.solution(y, nu)
        assert _close(x, x_ref)
        stat = p.h_diag * x_ref + p.h_rows.T.dot(p.h_rows.dot(x_ref)) + y
        verdict = kkt.kkt_verdict_numpy(stack.dot(x_ref), limits[0], limits[1], ws.index,
                                        ws.sign, ws.side, nu, b, stat, y, *tols)
        assert accepted == verdict[0]
        if not accepted:
            assert np.array_equal(active, verdict[1]) and np.array_equal(side, verdict[2])
