"""Interface constraint (18), u_V(x1, x2, u2) + Nᵀτ0 = Sᵀτ + Σ J_cᵀ f, with the context the
proposed controller prepares.

Expectations from MuJoCo's own terms: M, h + D v, τ_g (qfrc_bias at v = 0), the subtree CoM
Jacobian J, J̄ = M⁻¹Jᵀ(JM⁻¹Jᵀ)⁻¹, Nᵀ = I − JᵀJ̄ᵀ and eq. (8) written out,
u_V = τ_g − 2κ Jᵀ(y1 − x2) − K_D (v − Jᵀ u2)."""

from __future__ import annotations

import numpy as np
import pytest
from mujoco_truth import perturbed_state

from anchorwbc.controllers import ControlReference, ProposedConfig, ProposedController
from anchorwbc.qp.constraints import InterfaceConstraint
from anchorwbc.qp.context import QPContext
from anchorwbc.qp.layout import VariableLayout

KAPPA, KD = 3000.0, 700.0  # not the defaults
STANCE = ("left", "right")
X2_OFFSET = np.array([0.02, -0.015, 0.01])  # x2 = y1 − e


@pytest.fixture()
def setup(truth, nominal):
    """(q, v, x2, controller) at a moving state with a CoM-model error."""
    q, v = perturbed_state(truth, seed=45)
    ctrl = ProposedController(nominal, ProposedConfig(kappa=KAPPA, kd=KD))
    ctrl.reset(q, v)
    ctrl.com_model.x2 = nominal.com - X2_OFFSET
    return q, v, ctrl.com_model.x2.copy(), ctrl


def _ctx(ctrl, q, v, layout: VariableLayout) -> QPContext:
    ctrl.model.update(q, v)
    ref = ControlReference(p_lip=ctrl.model.com + 0.01, v_lip=np.zeros(3), a_lip=np.zeros(3),
                           stance=STANCE)
    targets, interface = ctrl.prepare(ref)
    return QPContext(ctrl.model, layout, ref, targets, interface)


def _rows(ctx, full: bool):
    con = InterfaceConstraint(full=full)
    k = con.num_rows(ctx.layout)
    rows, lo, hi = np.zeros((k, ctx.layout.n)), np.zeros(k), np.zeros(k)
    con.fill(ctx, rows, lo, hi, True)
    np.testing.assert_array_equal(lo, hi)
    return rows, lo


class Expected:
    """The interface's terms from MuJoCo at (q, v, x2)."""

    def __init__(self, truth, q, v, x2):
        truth.set(q, np.zeros(truth.nv))
        self.tau_g = truth.d.qfrc_bias.copy()
        truth.set(q, v)
        self.v = v
        self.M, self.passive = truth.mass_matrix(), truth.passive()
        self.J = truth.com_jac()
        m_inv_jt = np.linalg.solve(self.M, self.J.T)
        self.jbar_t = (m_inv_jt @ np.linalg.inv(self.J @ m_inv_jt)).T
        self.n_t = np.eye(truth.nv) - self.J.T @ self.jbar_t
        self.e = truth.com() - x2

    def u_v(self, u2):
        return (self.tau_g - 2.0 * KAPPA * self.J.T @ self.e
                - KD * (self.v - self.J.T @ u2))


def test_reduced_rows_are_jbar_t_of_u1_minus_u_v(truth, setup):
    q, v, x2, ctrl = setup
    lay = VariableLayout(truth.nv, truth.nu, STANCE, with_tau=False)
    ctx = _ctx(ctrl, q, v, lay)
    rows, lo = _rows(ctx, full=False)
    assert rows.shape == (3, lay.n)
    ex = Expected(truth, q, v, x2)
    rng = np.random.default_rng(46)
    x = rng.normal(0.0, 1.0, lay.n)
    x[lay.f] *= 50.0
    qdd, u2 = x[lay.qdd], x[lay.u2]
    u1 = ex.M @ qdd + ex.passive  # Sᵀτ + Σ J_cᵀ f by the dynamics (17)
    expected = ex.jbar_t @ (u1 - ex.u_v(u2))
    np.testing.assert_allclose(rows @ x - lo, expected, rtol=0,
                               atol=1e-8 * np.abs(ex.jbar_t @ u1).max())
    # and the u2 that makes them hold moves the CoM as the interface asks
    a_u2 = rows[:, lay.u2]
    x[lay.u2] = np.linalg.solve(a_u2, lo - rows[:, lay.qdd] @ qdd)
    assert np.abs(ex.jbar_t @ (u1 - ex.u_v(x[lay.u2]))).max() < 1e-8 * np.abs(u1).max()


def test_full_rows_are_u1_minus_u_v_minus_null_space_torque(truth, setup):
    q, v, x2, ctrl = setup
    lay = VariableLayout(truth.nv, truth.nu, STANCE, with_tau=True, with_tau0=True)
    ctx = _ctx(ctrl, q, v, lay)
    rows, lo = _rows(ctx, full=True)
    assert rows.shape == (truth.nv, lay.n)
    ex = Expected(truth, q, v, x2)
    rng = np.random.default_rng(47)
    x = rng.normal(0.0, 1.0, lay.n)
    x[lay.f] *= 50.0
    x[lay.tau] *= 20.0
    x[lay.tau0] *= 10.0
    truth.set(q, v)
    u1 = np.r_[np.zeros(6), x[lay.tau]] + truth.contact_generalized(
        STANCE, x[lay.f].reshape(2, 4, 3))
    expected = u1 - ex.u_v(x[lay.u2]) - ex.n_t @ x[lay.tau0]
    np.testing.assert_allclose(rows @ x - lo, expected, rtol=0,
                               atol=1e-8 * np.abs(u1).max())


def test_full_and_reduced_forms_agree(truth, setup):
    """For (v̇, τ, f) consistent with the dynamics and τ0 = u1 − u_V, the full residual is
    Jᵀ times the reduced one; the u2 zeroing the reduced rows satisfies all full rows."""
    q, v, x2, ctrl = setup
    rng = np.random.default_rng(48)
    tau = rng.normal(0.0, 30.0, truth.nu)
    f = rng.normal(0.0, 60.0, (2, 4, 3))
    f[..., 2] += 200.0
    qacc = truth.forward(q, v, tau, STANCE, f)
    ex = Expected(truth, q, v, x2)
    u1 = np.r_[np.zeros(6), tau] + truth.contact_generalized(STANCE, f)
    red = VariableLayout(truth.nv, truth.nu, STANCE, with_tau=False)
    full = VariableLayout(truth.nv, truth.nu, STANCE, with_tau=True, with_tau0=True)
    rows_r, lo_r = _rows(_ctx(ctrl, q, v, red), full=False)
    rows_f, lo_f = _rows(_ctx(ctrl, q, v, full), full=True)

    def residuals(u2):
        xr = np.zeros(red.n)
        xr[red.qdd], xr[red.f], xr[red.u2] = qacc, f.reshape(-1), u2
        xf = np.zeros(full.n)
        xf[full.qdd], xf[full.tau], xf[full.f], xf[full.u2] = qacc, tau, f.reshape(-1), u2
        xf[full.tau0] = u1 - ex.u_v(u2)
        return rows_r @ xr - lo_r, rows_f @ xf - lo_f

    scale = np.abs(u1).max()
    u2 = rng.normal(0.0, 0.1, 3)
    r_red, r_full = residuals(u2)
    assert np.abs(r_red).max() > 1.0  # an arbitrary u2 violates (18)
    np.testing.assert_allclose(r_full, ex.J.T @ r_red, rtol=0, atol=1e-8 * scale)
    # the u2 of the reduced rows
    a_u2 = rows_r[:, red.u2]
    u2_star = u2 - np.linalg.solve(a_u2, r_red)
    r_red, r_full = residuals(u2_star)
    assert np.abs(r_red).max() < 1e-8 * scale
    assert np.abs(r_full).max() < 1e-8 * scale
