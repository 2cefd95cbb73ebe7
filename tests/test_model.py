"""Identities of the rigid-body dynamics computed by the controller's nominal model."""

from __future__ import annotations

import mujoco
import numpy as np
from conftest import random_state

from anchorwbc.world import MujocoWorld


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


def test_nominal_model_is_independent_of_world(robot, model):
    """Perturbing the world's masses does not change the controller's model."""
    world = MujocoWorld(robot)
    assert model.model is not world.model and model.data is not world.data
    world.model.body_mass[:] *= 1.5
    state = world.state()
    model.update(state.q, state.v)
    assert model.mass == np.sum(model.model.body_mass)
    assert abs(model.mass - robot.total_mass) < 1e-9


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


def _reference_terms(model, q, v):
    """The outputs recomputed on a fresh MjData by MuJoCo's full position/velocity passes."""
    m = model.model
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:] = q, v
    mujoco.mj_fwdPosition(m, d)
    mujoco.mj_fwdVelocity(m, d)
    ref = {"M": np.zeros((m.nv, m.nv)), "J": np.zeros((3, m.nv)), "bias": d.qfrc_bias.copy(),
           "com": d.subtree_com[model.root].copy()}
    mujoco.mj_fullM(m, d, ref["M"])
    mujoco.mj_jacSubtreeCom(m, d, ref["J"], model.root)
    frames = {s: (d.site_xpos[model.sole_sites[s]], d.site_xmat[model.sole_sites[s]],
                  model.sole_bodies[s]) for s in model.feet}
    frames["torso"] = (d.xpos[model.torso_body], d.xmat[model.torso_body], model.torso_body)
    for name, (pos, xmat, body) in frames.items():
        jac, jdot = np.zeros((6, m.nv)), np.zeros((6, m.nv))
        mujoco.mj_jac(m, d, jac[0:3], jac[3:6], pos, body)
        mujoco.mj_jacDot(m, d, jdot[0:3], jdot[3:6], pos, body)
        ref[name] = {"pos": pos.copy(), "rot": xmat.reshape(3, 3).copy(), "jac": jac,
                     "jdot_v": jdot @ v, "vel": jac @ v}
    rot, o = d.xmat[model.root].reshape(3, 3), d.xpos[model.root]
    r = ref["com"] - o
    ref["A_ang"] = rot @ ref["M"][3:6] - np.cross(r, ref["M"][0:3].T).T
    mujoco.mj_solveM(m, d, x := np.zeros((1, m.nv)), np.ones((1, m.nv)))
    ref["minv_1"] = x[0]
    return ref


def test_update_matches_full_forward_pass(model):
    """update() runs only some MuJoCo stages; its outputs equal the full passes' ones."""
    rng = np.random.default_rng(9)
    for _ in range(10):
        q, v = random_state(model, rng, scale=1.0)
        model.update(q, v)
        ref = _reference_terms(model, q, v)
        for key in ("M", "bias", "com"):
            np.testing.assert_array_equal(getattr(model, key), ref[key], err_msg=key)
        np.testing.assert_array_equal(model.solve_M(np.ones(model.nv)), ref["minv_1"])
        np.testing.assert_allclose(model.J, ref["J"], rtol=0, atol=1e-14)
        np.testing.assert_allclose(model.A_ang, ref["A_ang"], rtol=0, atol=1e-12)
        for name in (*model.feet, "torso"):
            frame = model.torso if name == "torso" else model.feet[name]
            for key in ("pos", "rot", "jac"):
                np.testing.assert_array_equal(getattr(frame, key), ref[name][key],
                                              err_msg=f"{name}.{key}")
            for key in ("jdot_v", "vel"):
                np.testing.assert_allclose(getattr(frame, key), ref[name][key], rtol=0,
                                           atol=1e-12, err_msg=f"{name}.{key}")


def test_outputs_are_updated_in_place(model):
    """References taken before update() see the new values (callers hold on to them)."""
    rng = np.random.default_rng(10)
    model.update(*random_state(model, rng))
    held = {"M": model.M, "J": model.J, "A_ang": model.A_ang, "q": model.q, "v": model.v,
            **{f"{s}.{k}": getattr(model.feet[s], k) for s in model.feet
               for k in ("pos", "rot", "jac", "jdot_v", "vel")},
            **{f"torso.{k}": getattr(model.torso, k) for k in ("pos", "rot", "jac", "jdot_v",
                                                              "vel")}}
    before = {k: a.copy() for k, a in held.items()}
    q, v = random_state(model, rng)
    model.update(q, v)
    current = {"M": model.M, "J": model.J, "A_ang": model.A_ang, "q": model.q, "v": model.v,
               **{f"{s}.{k}": getattr(model.feet[s], k) for s in model.feet
                  for k in ("pos", "rot", "jac", "jdot_v", "vel")},
               **{f"torso.{k}": getattr(model.torso, k) for k in ("pos", "rot", "jac",
                                                                 "jdot_v", "vel")}}
    for k, a in held.items():
        assert a is current[k], k
        assert not np.array_equal(a, before[k]), k


def test_copies_and_pickles_keep_outputs_linked(model):
    """A copy owns its MjData; its (view) outputs still follow its own update()."""
    import copy
    import pickle

    rng = np.random.default_rng(11)
    q, v = random_state(model, rng)
    model.update(q, v)
    for make_clone in (copy.deepcopy, lambda x: pickle.loads(pickle.dumps(x))):
        clone = make_clone(model)
        assert clone.data is not model.data
        np.testing.assert_array_equal(clone.A_ang, model.A_ang)
        np.testing.assert_array_equal(clone.feet["left"].jdot_v, model.feet["left"].jdot_v)
        q1, v1 = random_state(model, rng)
        clone.update(q1, v1)
        model.update(q1, v1)
        for s in model.feet:
            for k in ("pos", "rot", "jac", "jdot_v", "vel"):
                np.testing.assert_array_equal(getattr(clone.feet[s], k),
                                              getattr(model.feet[s], k))
        np.testing.assert_array_equal(clone.J, model.J)
        np.testing.assert_array_equal(clone.bias, model.bias)


def test_compiled_last_stage_equals_numpy_bit_for_bit(model):
    """The update's NumPy stage in one kernel (anchorwbc.kernels.model_terms) writes the
    very bits of the NumPy calls, at random states (both feet's corners, the centroidal
    rows and momenta, τ_g, D v, the frames' J v and J̇ v)."""
    from anchorwbc import kernels
    from anchorwbc.kernels import model_terms

    if not (kernels.ENABLED and model_terms.AVAILABLE):
        import pytest

        pytest.skip("numba kernels off or NumPy's BLAS not found")
    assert model._tail_args is not None
    rng = np.random.default_rng(7)
    outputs = ("_kin_v", "_cmap", "_centroidal", "_momenta", "_tau_g", "_damping",
               "_offsets", "_corner_map", "_corner_jac")
    args = model._tail_args
    try:
        for _ in range(20):
            q, v = random_state(model, rng)
            model._tail_args = args
            model.update(q, v)
            compiled = [getattr(model, k).copy() for k in outputs]
            model._tail_args = None
            model.update(q, v)
            for name, a in zip(outputs, compiled, strict=True):
                assert np.array_equal(a, getattr(model, name)), name
    finally:
        model._tail_args = args
