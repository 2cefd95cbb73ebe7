"""Identities of the rigid-body dynamics computed by the controller's nominal model."""

from __future__ import annotations

import mujoco
import numpy as np
from conftest import random_state

from anchorwbc.world import World


def test_mass_matrix_symmetric_positive_definite(model):
    rng = np.random.default_rng(1)
    for _ in range(5):
        model.update(*random_state(model, rng))
        np.testing.assert_array_equal(model.M, model.M.T)
        assert np.linalg.eigvalsh(model.M).min() > 0.0


def test_task_space_inertia_is_total_mass(model):
    """Λ = (J M⁻¹ Jᵀ)⁻¹ = m I (paper, after eq. 9) to 1e-8 relative."""
    rng = np.random.default_rng(2)
    for _ in range(5):
        model.update(*random_state(model, rng))
        lam = np.linalg.inv(model.J @ np.linalg.solve(model.M, model.J.T))
        np.testing.assert_allclose(lam, model.mass * np.eye(3), rtol=0, atol=1e-8 * model.mass)


def test_energy_identity_lemma1(model):
    """vᵀ Ṁ v = 2 vᵀ C v (Lemma 1), Ṁ by central differences along v, C v = bias − τ_g."""
    rng = np.random.default_rng(3)
    h = 1e-6
    for _ in range(5):
        q, v = random_state(model, rng)
        mats = []
        for sign in (-1.0, 1.0):
            qs = q.copy()
            mujoco.mj_integratePos(model.model, qs, v, sign * h)
            model.update(qs, v)
            mats.append(model.M.copy())
        mdot = (mats[1] - mats[0]) / (2 * h)
        model.update(q, v)
        cv = model.bias - model.tau_g
        lhs, rhs = v @ mdot @ v, 2.0 * v @ cv
        assert abs(lhs - rhs) < 1e-5 * max(1.0, abs(rhs))


def test_gravity_term_is_potential_gradient(model):
    rng = np.random.default_rng(4)
    q, _ = random_state(model, rng)
    model.update(q, np.zeros(model.nv))
    np.testing.assert_allclose(model.bias, model.tau_g, atol=1e-9)


def test_centroidal_angular_momentum_matches_mujoco(model):
    rng = np.random.default_rng(5)
    q, v = random_state(model, rng)
    model.update(q, v)
    mujoco.mj_subtreeVel(model.model, model.data)
    np.testing.assert_allclose(model.angular_momentum, model.data.subtree_angmom[model.root],
                               rtol=1e-10, atol=1e-10)


def test_jdot_v_matches_finite_difference(model):
    rng = np.random.default_rng(6)
    q, v = random_state(model, rng)
    h = 1e-7
    model.update(q, v)
    j0 = {s: model.feet[s].jac.copy() for s in model.feet}
    jd = {s: model.feet[s].jdot_v.copy() for s in model.feet}
    q1 = q.copy()
    mujoco.mj_integratePos(model.model, q1, v, h)
    model.update(q1, v)
    for s in model.feet:
        np.testing.assert_allclose((model.feet[s].jac - j0[s]) / h @ v, jd[s],
                                   atol=1e-4 * max(1.0, np.abs(jd[s]).max()))


def test_solve_m_matches_dense_solve(model):
    rng = np.random.default_rng(7)
    model.update(*random_state(model, rng))
    rhs = rng.normal(size=(model.nv, 3))
    np.testing.assert_allclose(model.solve_M(rhs), np.linalg.solve(model.M, rhs), atol=1e-10)


def test_nominal_model_is_independent_of_world(desc, model):
    """Perturbing the world's masses does not change the controller's model."""
    world = World(desc)
    assert model.model is not world.model and model.data is not world.data
    world.model.body_mass[:] *= 1.5
    state = world.state()
    model.update(state.q, state.v)
    assert model.mass == np.sum(model.model.body_mass)
    assert abs(model.mass - desc.total_mass) < 1e-9


def test_corner_jacobians_and_jdot_by_finite_differences(model):
    """J_c v is the corners' velocity and J̇_c v their acceleration at v̇ = 0."""
    rng = np.random.default_rng(8)
    q, v = random_state(model, rng)
    h = 1e-6
    model.update(q, v)
    p0 = model.corner_positions("left").copy()
    jc = model.corner_jacobians("left").copy()
    acc = model.corner_jdot_v("left").copy()
    q1 = q.copy()
    mujoco.mj_integratePos(model.model, q1, v, h)
    model.update(q1, v)
    vel_fd = (model.corner_positions("left") - p0) / h
    np.testing.assert_allclose(jc @ v, vel_fd, atol=1e-4 * max(1.0, np.abs(vel_fd).max()))
    jc1 = model.corner_jacobians("left")
    acc_fd = (jc1 - jc) @ v / h
    np.testing.assert_allclose(acc, acc_fd, atol=1e-3 * max(1.0, np.abs(acc_fd).max()))
