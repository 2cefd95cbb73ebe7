"""Friction pyramids (20): |f_x|, |f_y| ≤ μ' f_z (μ' = μ/√2 inscribed, μ otherwise),
f_min·load ≤ f_z ≤ f_max per corner, and the contact-blending bound on a foot's total
normal force, Σ f_z ≤ F load / (1 − load) with F = ½ m g (m, g from MuJoCo's model)."""

from __future__ import annotations

import numpy as np
import pytest
from mujoco_truth import perturbed_state, reference

from anchorwbc.qp.constraints import FrictionConstraint

MU = 0.6
FZ_MIN, FZ_MAX = 5.0, 800.0
STANCE = ("left", "right")
TOL = 1e-9


def _ctx(truth, make_ctx, load=None, stance=STANCE):
    q, v = perturbed_state(truth, seed=39)
    return make_ctx(q, v, reference(stance=stance, load=load or {}))


def _accepts(ctx, con, forces) -> bool:
    """Whether corner forces (corners, 3) satisfy the block's rows and bounds."""
    lay = ctx.layout
    k = con.num_rows(lay)
    rows, lo, hi = np.zeros((k, lay.n)), np.zeros(k), np.zeros(k)
    con.fill(ctx, rows, lo, hi, True)
    lb, ub = np.full(lay.n, -np.inf), np.full(lay.n, np.inf)
    con.fill_bounds(ctx, lb, ub)
    x = np.zeros(lay.n)
    x[lay.f] = np.asarray(forces, dtype=float).reshape(-1)
    y = rows @ x
    return bool(np.all(y >= lo - TOL) and np.all(y <= hi + TOL)
                and np.all(x >= lb - TOL) and np.all(x <= ub + TOL))


def _forces(n_corners: int, fz: float = 100.0) -> np.ndarray:
    f = np.zeros((n_corners, 3))
    f[:, 2] = fz
    return f


@pytest.mark.parametrize("inscribed", [True, False])
@pytest.mark.parametrize(("axis", "sign"), [(0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0)])
def test_tangential_force_limited_by_the_pyramid(truth, make_ctx, inscribed, axis,
                                                 sign):
    ctx = _ctx(truth, make_ctx)
    con = FrictionConstraint(mu=MU, fz_min=FZ_MIN, fz_max=FZ_MAX, inscribed=inscribed)
    mu_edge = MU / np.sqrt(2.0) if inscribed else MU
    for corner in (0, 5):
        f = _forces(8)
        assert _accepts(ctx, con, f)
        f[corner, axis] = sign * 0.99 * mu_edge * f[corner, 2]
        assert _accepts(ctx, con, f)
        f[corner, axis] = sign * 1.01 * mu_edge * f[corner, 2]
        assert not _accepts(ctx, con, f)


def test_inscribed_pyramid_rejects_the_cone_boundary_diagonal(truth, make_ctx):
    """A force inside the Coulomb cone but outside the inscribed pyramid is rejected."""
    ctx = _ctx(truth, make_ctx)
    f = _forces(8)
    f[3, 0:2] = 0.9 * MU * f[3, 2] * np.array([1.0, 0.0])  # ‖f_t‖ = 0.9 μ f_z
    assert not _accepts(ctx, FrictionConstraint(mu=MU), f)
    assert _accepts(ctx, FrictionConstraint(mu=MU, inscribed=False), f)
    f[3, 0:2] = 0.99 * MU * f[3, 2] * np.array([1.0, 1.0]) / np.sqrt(2.0)  # diagonal, inside
    assert _accepts(ctx, FrictionConstraint(mu=MU), f)


@pytest.mark.parametrize("load", [1.0, 0.5, 0.2])
def test_normal_force_bounds_per_corner(truth, make_ctx, load):
    ctx = _ctx(truth, make_ctx, load={"left": load})
    con = FrictionConstraint(mu=MU, fz_min=FZ_MIN, fz_max=FZ_MAX)
    low = FZ_MIN * load  # the lower bound is scaled by the foot's load
    for corner, fz, ok in [(0, low + 1e-3, True), (0, low - 1e-3, False),
                           (5, FZ_MIN + 1e-3, True), (5, FZ_MIN - 1e-3, False),
                           (5, FZ_MAX - 1e-3, True), (5, FZ_MAX + 1e-3, False),
                           (1, -1.0, False)]:
        f = _forces(8, fz=FZ_MIN * 2)
        f[0:4, 2] = min(2 * low, 2 * FZ_MIN)  # the blended foot stays below its total bound
        f[corner, 2] = fz
        assert _accepts(ctx, con, f) == ok, (corner, fz)


@pytest.mark.parametrize("load", [0.1, 0.25, 0.5, 0.8])
def test_blended_foot_total_normal_force(truth, make_ctx, load):
    """Σ f_z of the blended foot ≤ ½ m g load/(1 − load); the other foot is unbounded."""
    ctx = _ctx(truth, make_ctx, load={"right": load})
    con = FrictionConstraint(mu=MU, fz_min=0.0, fz_max=1e5)
    weight = truth.mass * -truth.gravity[2]
    bound = 0.5 * weight * load / (1.0 - load)
    f = _forces(8, fz=0.0)
    f[0:4, 2] = weight  # the fully loaded left foot: 4 m g in all, no total bound
    for total, ok in [(0.999 * bound, True), (1.001 * bound, False)]:
        f[4:8, 2] = total / 4.0
        assert _accepts(ctx, con, f) == ok, total


def test_load_limits(truth, make_ctx):
    con = FrictionConstraint(mu=MU, fz_min=0.0, fz_max=1e5)
    # load 0 (or below): the foot carries nothing
    for load in (0.0, -0.3):
        ctx = _ctx(truth, make_ctx, load={"left": load})
        f = _forces(8, fz=0.0)
        assert _accepts(ctx, con, f)
        f[0, 2] = 1e-3
        assert not _accepts(ctx, con, f)
    # load 1 (or above, or not given): no total bound
    for load in ({"left": 1.0}, {"left": 1.7}, {}):
        ctx = _ctx(truth, make_ctx, load=load)
        assert _accepts(ctx, con, _forces(8, fz=0.9e5))
