"""Tikhonov terms ε ‖x_block‖²; for τ eliminated, ε ‖τ‖² with τ = T x + t0 from (17)."""

from __future__ import annotations

import numpy as np
import pytest
from mujoco_truth import perturbed_state, reference, term_value

from anchorwbc.qp.tasks import Regularization

STANCE = ("left", "right")


@pytest.mark.parametrize("block", ["qdd", "tau", "f", "u2"])
def test_identity_on_its_block(truth, make_ctx, block):
    q, v = perturbed_state(truth, seed=26)
    ctx = make_ctx(q, v, reference(stance=STANCE), with_tau=True)
    cols, a, b = Regularization(block, 1e-3).residual(ctx)
    assert cols == getattr(ctx.layout, block) and a is None and b is None
    x = np.random.default_rng(27).normal(size=ctx.layout.n)
    assert term_value((cols, a, b), x) == pytest.approx(float(x[cols] @ x[cols]))


def test_eliminated_tau_is_regularised_through_the_dynamics(truth, make_ctx):
    """ε ‖T x + t0‖² is ε ‖τ‖² for the torques τ that produce (v̇, f) in MuJoCo."""
    q, v = perturbed_state(truth, seed=28)
    rng = np.random.default_rng(29)
    tau = rng.normal(0.0, 40.0, truth.nu)
    f = rng.normal(0.0, 50.0, (2, 4, 3))
    qacc = truth.forward(q, v, tau, STANCE, f)
    ctx = make_ctx(q, v, reference(stance=STANCE), with_tau=False)
    lay = ctx.layout
    x = np.zeros(lay.n)
    x[lay.qdd], x[lay.f] = qacc, f.reshape(-1)
    term = Regularization("tau", 1.0).residual(ctx)
    cols, t, minus_t0 = term
    assert (cols.start, cols.stop) == (0, lay.n)
    np.testing.assert_allclose(t @ x - minus_t0, tau, rtol=0, atol=1e-7 * np.abs(tau).max())
    assert term_value(term, x) == pytest.approx(tau @ tau, rel=1e-8)


@pytest.mark.parametrize(("block", "options"), [("tau0", {}), ("u2", {"with_u2": False})])
def test_empty_block_is_inactive(truth, make_ctx, block, options):
    q, v = perturbed_state(truth, seed=30)
    ctx = make_ctx(q, v, reference(stance=STANCE), **options)
    assert Regularization(block, 1.0).residual(ctx) is None
