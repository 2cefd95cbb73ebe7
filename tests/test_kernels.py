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
    scale = max(1.0, float(np.abs(b).max())) if b.size else 1.0
    return a.shape == b.shape and bool(np.all(np.abs(a - b) <= RTOL * scale))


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
    from anchorwbc.scenarios.walk import build_walk, walk_tree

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
            rows.append((out.tau.copy(), out.qdd.copy(), qp.problem.C.copy()))
        outs[mode] = rows
    for (ta, qa, ca), (tb, qb, cb) in zip(outs[True], outs[False], strict=True):
        assert _close(ta, tb) and _close(qa, qb) and _close(ca, cb)


def test_warmup_compiles_every_kernel():
    assert kernels.warmup() >= 0.0
