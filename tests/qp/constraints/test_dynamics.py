"""Dynamics rows (17): M v̇ + h + D v = Sᵀτ + Σ J_cᵀ f, checked with MuJoCo's forward
dynamics (v̇ of given torques and corner forces) and MuJoCo's M, qfrc_bias, qfrc_passive."""

from __future__ import annotations

import numpy as np
import pytest
from mujoco_truth import perturbed_state, reference

from anchorwbc.qp.constraints import DynamicsConstraint

STANCES = [("left", "right"), ("right",), ()]


def _block(ctx):
    con = DynamicsConstraint()
    k = con.num_rows(ctx.layout)
    rows, lo, hi = np.zeros((k, ctx.layout.n)), np.zeros(k), np.zeros(k)
    con.fill(ctx, rows, lo, hi, True)
    return rows, lo, hi


def _x(lay, qacc, tau, f):
    x = np.zeros(lay.n)
    x[lay.qdd], x[lay.f] = qacc, np.asarray(f).reshape(-1)
    if lay.with_tau:
        x[lay.tau] = tau
    return x


@pytest.mark.parametrize("with_tau", [True, False])
@pytest.mark.parametrize("stance", STANCES)
def test_mujoco_forward_dynamics_satisfies_the_rows(truth, make_ctx, stance,
                                                    with_tau):
    q, v = perturbed_state(truth, seed=31)
    rng = np.random.default_rng(32)
    tau = rng.normal(0.0, 40.0, truth.nu)
    f = rng.normal(0.0, 60.0, (len(stance), 4, 3))
    qacc = truth.forward(q, v, tau, stance, f)
    ctx = make_ctx(q, v, reference(stance=stance), with_tau=with_tau)
    rows, lo, hi = _block(ctx)
    assert rows.shape[0] == (truth.nv if with_tau else 6)
    np.testing.assert_array_equal(lo, hi)
    r = rows @ _x(ctx.layout, qacc, tau, f) - lo
    scale = np.abs(truth.mass_matrix() @ qacc).max()
    assert np.abs(r).max() < 1e-9 * scale


@pytest.mark.parametrize("with_tau", [True, False])
def test_row_residual_is_the_dynamics_residual(truth, make_ctx, with_tau):
    """For any x the rows' residual is M v̇ + h + D v − Sᵀτ − Σ J_cᵀ f (MuJoCo's terms)."""
    q, v = perturbed_state(truth, seed=33)
    stance = ("left", "right")
    rng = np.random.default_rng(34)
    qacc, tau = rng.normal(0.0, 2.0, truth.nv), rng.normal(0.0, 40.0, truth.nu)
    f = rng.normal(0.0, 60.0, (2, 4, 3))
    ctx = make_ctx(q, v, reference(stance=stance), with_tau=with_tau)
    rows, lo, _ = _block(ctx)
    truth.set(q, v)
    u1 = np.r_[np.zeros(6), tau] + truth.contact_generalized(stance, f)
    expected = truth.mass_matrix() @ qacc + truth.passive() - u1
    k = rows.shape[0]
    np.testing.assert_allclose(rows @ _x(ctx.layout, qacc, tau, f) - lo, expected[:k],
                               rtol=0, atol=1e-9 * np.abs(expected).max())
