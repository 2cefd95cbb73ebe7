"""Contact rows (19): stance soles fixed, J_foot v̇ + J̇_foot v = 0, against MuJoCo's sole
site Jacobian and finite differences of the sole and corner velocities."""

from __future__ import annotations

import numpy as np
import pytest
from mujoco_truth import perturbed_state, reference

from anchorwbc.qp.constraints import ContactConstraint


def _block(ctx):
    con = ContactConstraint()
    k = con.num_rows(ctx.layout)
    rows, lo, hi = np.zeros((k, ctx.layout.n)), np.zeros(k), np.zeros(k)
    con.fill(ctx, rows, lo, hi, True)
    return rows, lo, hi


@pytest.mark.parametrize("stance", [("left", "right"), ("left",), ("right",)])
def test_row_residual_is_the_sole_acceleration(truth, make_ctx, stance):
    """rows v̇ − lo = the sole's (linear, angular) acceleration along q̇ = v, v̇."""
    q, v = perturbed_state(truth, seed=35)
    qacc = np.random.default_rng(36).normal(0.0, 2.0, truth.nv)
    ctx = make_ctx(q, v, reference(stance=stance))
    rows, lo, hi = _block(ctx)
    assert rows.shape == (6 * len(stance), ctx.layout.n)
    np.testing.assert_array_equal(lo, hi)
    others = np.ones(ctx.layout.n, dtype=bool)
    others[ctx.layout.qdd] = False
    assert not rows[:, others].any()  # only v̇ enters
    x = np.zeros(ctx.layout.n)
    x[ctx.layout.qdd] = qacc
    acc = np.concatenate([truth.rate(lambda s=s: truth.site_jac(s) @ truth.d.qvel, q, v, qacc)
                          for s in stance])
    np.testing.assert_allclose(rows @ x - lo, acc, rtol=0, atol=1e-6 * np.abs(acc).max())


def test_accelerations_meeting_the_rows_keep_the_corners_still(truth, make_ctx):
    """At a stance state (soles at rest), any v̇ satisfying the rows gives zero acceleration
    at all four corners of both soles: J_c v̇ + J̇_c v = 0."""
    stance = ("left", "right")
    q, v = perturbed_state(truth, seed=37)
    truth.set(q, v)
    jac = np.vstack([truth.site_jac(s) for s in stance])
    v = v - np.linalg.pinv(jac) @ (jac @ v)  # soles at rest, the rest of the body moving
    assert np.abs(v).max() > 0.1
    ctx = make_ctx(q, v, reference(stance=stance))
    rows, lo, _ = _block(ctx)
    lay = ctx.layout
    # a solution of the rows: particular + null-space part
    a_rows = rows[:, lay.qdd]
    qacc = np.linalg.lstsq(a_rows, lo, rcond=None)[0]
    null = np.linalg.svd(a_rows)[2][12:]
    qacc += null.T @ np.random.default_rng(38).normal(0.0, 3.0, null.shape[0])
    x = np.zeros(lay.n)
    x[lay.qdd] = qacc
    np.testing.assert_allclose(rows @ x, lo, atol=1e-9)
    for side in stance:
        for j in range(4):
            acc = truth.rate(lambda s=side, j=j: truth.corner_jacs(s)[j] @ truth.d.qvel,
                             q, v, qacc)
            np.testing.assert_allclose(acc, np.zeros(3), atol=1e-6)
    # while an acceleration violating the rows moves the corners
    x[lay.qdd] = qacc + np.linalg.pinv(a_rows)[:, 2]  # +1 m/s² on the left sole, z
    acc = truth.rate(lambda: truth.corner_jacs("left")[0] @ truth.d.qvel, q, v, x[lay.qdd])
    np.testing.assert_allclose(acc, [0.0, 0.0, 1.0], atol=1e-6)
