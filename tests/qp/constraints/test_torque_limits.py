"""Torque limits (21): |τ| ≤ scale · effort, the effort being the world model's actuator
force range.  With τ eliminated the rows are τ = M_a v̇ + (h + D v)_a − (Σ J_cᵀ f)_a, checked
against the torques that produce (v̇, f) in MuJoCo's forward dynamics."""

from __future__ import annotations

import numpy as np
import pytest
from mujoco_truth import perturbed_state, reference

from anchorwbc.qp.constraints import TorqueLimits

STANCE = ("left", "right")
SCALE = 0.8


def _rows(ctx, con):
    k = con.num_rows(ctx.layout)
    rows, lo, hi = np.zeros((k, ctx.layout.n)), np.zeros(k), np.zeros(k)
    con.fill(ctx, rows, lo, hi, True)
    return rows, lo, hi


def _consistent_x(truth, make_ctx, tau, seed=40):
    """Context with τ eliminated and x = (v̇, f) produced by τ and random corner forces."""
    q, v = perturbed_state(truth, seed=seed)
    f = np.random.default_rng(seed + 1).normal(0.0, 60.0, (2, 4, 3))
    qacc = truth.forward(q, v, tau, STANCE, f)
    ctx = make_ctx(q, v, reference(stance=STANCE), with_tau=False)
    x = np.zeros(ctx.layout.n)
    x[ctx.layout.qdd], x[ctx.layout.f] = qacc, f.reshape(-1)
    return ctx, x


def test_eliminated_rows_reproduce_the_torques_and_limits(truth, make_ctx):
    tau = np.random.default_rng(42).uniform(-0.5, 0.5, truth.nu) * truth.effort
    ctx, x = _consistent_x(truth, make_ctx, tau)
    rows, lo, hi = _rows(ctx, TorqueLimits(SCALE))
    assert rows.shape == (truth.nu, ctx.layout.n)
    y = rows @ x
    tol = 1e-7 * np.abs(tau).max()
    # the rows are τ − t0 and the bounds ∓ scale · effort − t0
    np.testing.assert_allclose(y - lo, tau + SCALE * truth.effort, rtol=0, atol=tol)
    np.testing.assert_allclose(hi - y, SCALE * truth.effort - tau, rtol=0, atol=tol)


@pytest.mark.parametrize("joint", [0, 7, 29])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_eliminated_rows_accept_inside_and_reject_outside(truth, make_ctx, joint,
                                                          sign):
    limit = SCALE * truth.effort
    for factor, ok in [(0.99, True), (1.01, False)]:
        tau = 0.3 * limit * np.random.default_rng(43).uniform(-1.0, 1.0, truth.nu)
        tau[joint] = sign * factor * limit[joint]
        ctx, x = _consistent_x(truth, make_ctx, tau)
        rows, lo, hi = _rows(ctx, TorqueLimits(SCALE))
        y = rows @ x
        inside = (y >= lo - 1e-6) & (y <= hi + 1e-6)
        assert inside[joint] == ok
        assert np.delete(inside, joint).all()


def test_tau_variable_gets_simple_bounds(truth, make_ctx):
    q, v = perturbed_state(truth, seed=44)
    ctx = make_ctx(q, v, reference(stance=STANCE), with_tau=True)
    con = TorqueLimits(SCALE)
    assert con.num_rows(ctx.layout) == 0
    lb, ub = np.full(ctx.layout.n, -np.inf), np.full(ctx.layout.n, np.inf)
    con.fill_bounds(ctx, lb, ub)
    np.testing.assert_allclose(lb[ctx.layout.tau], -SCALE * truth.effort, rtol=1e-15)
    np.testing.assert_allclose(ub[ctx.layout.tau], SCALE * truth.effort, rtol=1e-15)
    others = np.ones(ctx.layout.n, dtype=bool)
    others[ctx.layout.tau] = False
    assert np.all(np.isinf(lb[others])) and np.all(np.isinf(ub[others]))
