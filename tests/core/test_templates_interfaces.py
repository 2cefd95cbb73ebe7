"""Templates Σ3 (eq. 2), Σ2 (eq. 3) and the interfaces (4) and (8)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import random_state

from anchorwbc.interfaces import EnergyShapingInterface, check_hurwitz, lip_interface
from anchorwbc.templates import ComIntegrator, LipModel


def test_lip_matrices_match_dynamics():
    lip = LipModel(height=1.0)
    a, b, c = lip.matrices()
    x = np.array([0.1, -0.2, 1.0, 0.3, 0.0, 0.0])
    zmp = np.array([0.05, -0.1])
    xdot = a @ x + b @ zmp
    np.testing.assert_allclose(xdot[3:], lip.acceleration(x[:3], zmp))
    np.testing.assert_allclose(lip.zmp(x[:3], xdot[3:]), zmp)
    np.testing.assert_allclose(c @ x, x[:3])
    assert lip.omega == pytest.approx(np.sqrt(9.81))


def test_interface_4_makes_integrator_track_lip():
    """Under (4) the error x2 − p_lip of Σ2 vs a LIP trajectory decays as exp(K t)."""
    lip = LipModel(height=1.0)
    a, b, _ = lip.matrices()
    x3 = np.array([0.0, 0.0, 1.0, 0.2, 0.1, 0.0])
    sigma2 = ComIntegrator(np.array([0.05, -0.03, 0.98]))
    gain = -15.0 * np.eye(3)
    dt, zmp = 1e-4, np.array([0.0, 0.0])
    e0 = np.linalg.norm(sigma2.x2 - x3[:3])
    for _ in range(3000):  # 0.3 s
        u2 = lip_interface(sigma2.x2, x3[:3], x3[3:], gain)
        sigma2.step(u2, dt)
        x3 = x3 + dt * (a @ x3 + b @ zmp)
    e = np.linalg.norm(sigma2.x2 - x3[:3])
    assert e < 2.0 * e0 * np.exp(-15.0 * 0.3)


def test_positive_gain_rejected():
    with pytest.raises(ValueError, match="Hurwitz"):
        check_hurwitz(15.0 * np.eye(3))
    check_hurwitz(-15.0 * np.eye(3))


def test_energy_shaping_interface_eq8(model):
    rng = np.random.default_rng(0)
    q, v = random_state(model, rng)
    model.update(q, v)
    iface = EnergyShapingInterface(kappa=5000.0, kd=1000.0)
    e, u2 = np.array([0.01, -0.02, 0.005]), np.array([0.1, 0.0, -0.05])
    expected = model.tau_g - 2 * 5000.0 * model.J.T @ e - 1000.0 * (v - model.J.T @ u2)
    np.testing.assert_allclose(iface(model.tau_g, model.J, e, v, u2), expected, atol=1e-9)
    # The CoM "force" it commands: J̄ᵀ u_V = m g ẑ − 2κ e − (J̄ᵀ K_D v) + K_D u2
    jbar_t = model.mass * model.J @ np.linalg.inv(model.M)
    np.testing.assert_allclose(jbar_t @ model.tau_g, [0, 0, model.mass * 9.81], atol=1e-8)
    with pytest.raises(ValueError):
        EnergyShapingInterface(kd=-1.0).kd_diag(model.nv)


def test_compiled_interface_terms_equal_numpy_bit_for_bit(recorded):
    """The proposed controller's prepare by one kernel (anchorwbc.kernels.interface) gives
    the NumPy form's u2_des (4), a and B of (8), J̄ᵀ and J̄ᵀB to the last bit, in the same
    layouts, on the recorded walk."""
    from anchorwbc.config import walk_tree
    from anchorwbc.scenarios.walk import build_walk

    ctrl = build_walk(walk_tree(controller="proposed"))[1]
    if not ctrl._fused_prepare:
        pytest.skip("numba kernels off or NumPy's BLAS not found")
    q, v, t, *_ = recorded[0]
    ctrl.reset(q, v, t)
    for q, v, _t, ref, x2 in recorded[::5]:
        ctrl.com_model.x2 = x2
        ctrl.model.update(q, v)
        out = []
        for fused in (True, False):
            ctrl._fused_prepare = fused
            targets, terms = ctrl.prepare(ref)
            out.append((targets.u2_des, terms.uv_a, terms.uv_B, terms.jbar_t,
                        terms.jbar_uv_B, ctrl._e, ctrl._jbar))
        ctrl._fused_prepare = True
        for a, b in zip(*out, strict=True):
            assert np.array_equal(a, b)
            assert a.flags.c_contiguous == b.flags.c_contiguous
            assert a.flags.f_contiguous == b.flags.f_contiguous
