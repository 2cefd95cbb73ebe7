"""State estimators: the perfect one passes the state; the noisy one adds Table I's Gaussian
floating-base noise (position, orientation as a base-frame rotation vector, linear velocity)
with the configured standard deviations, from its own seeded generator."""

from __future__ import annotations

import numpy as np
import pytest

from anchorwbc.estimation import (
    EstimatorConfig,
    NoisyEstimator,
    PerfectEstimator,
    make_estimator,
)
from anchorwbc.world import FootContact, RobotState

SIGMA_P, SIGMA_R, SIGMA_V = 0.01, 0.02, 0.05  # m, rad, m/s: distinct, so swaps show
DRAWS = 4000
# relative tolerance of a standard deviation from DRAWS samples: SE ≈ 1/√(2 N) ≈ 1.1 %
STD_RTOL = 0.06


def _quat_to_matrix(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _rotvec(r: np.ndarray) -> np.ndarray:
    angle = np.arccos(np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0))
    w = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    return w * (0.5 if angle < 1e-9 else angle / (2.0 * np.sin(angle)))


@pytest.fixture(scope="module")
def state() -> RobotState:
    rng = np.random.default_rng(0)
    q = np.zeros(37)
    q[0:3] = (0.1, -0.2, 1.05)
    quat = np.array([0.9, 0.1, -0.2, 0.35])
    q[3:7] = quat / np.linalg.norm(quat)
    q[7:] = rng.normal(0.0, 0.3, 30)
    v = rng.normal(0.0, 0.5, 36)
    feet = {s: FootContact(True, 4, 600.0) for s in ("left", "right")}
    return RobotState(1.25, q, v, feet)


def _draws(est, state, n=DRAWS):
    return [est(state) for _ in range(n)]


def test_perfect_estimator_passes_the_state(state):
    assert PerfectEstimator()(state) is state
    assert make_estimator(EstimatorConfig()) is None  # the runners then pass the true state


def test_noise_has_the_configured_standard_deviations(state):
    q0, v0 = state.q.copy(), state.v.copy()
    out = _draws(NoisyEstimator(SIGMA_P, SIGMA_R, SIGMA_V, seed=3), state)
    np.testing.assert_array_equal(state.q, q0)  # the input is not modified
    np.testing.assert_array_equal(state.v, v0)
    dp = np.array([s.q[0:3] - q0[0:3] for s in out])
    dv = np.array([s.v[0:3] - v0[0:3] for s in out])
    r0 = _quat_to_matrix(q0[3:7])
    dr = np.array([_rotvec(r0.T @ _quat_to_matrix(s.q[3:7])) for s in out])  # base frame
    for name, d, sigma in (("position", dp, SIGMA_P), ("orientation", dr, SIGMA_R),
                           ("velocity", dv, SIGMA_V)):
        np.testing.assert_allclose(d.std(axis=0), sigma, rtol=STD_RTOL, err_msg=name)
        assert np.all(np.abs(d.mean(axis=0)) < 4.0 * sigma / np.sqrt(DRAWS)), name
    # the nine components are independent
    corr = np.corrcoef(np.hstack([dp, dr, dv]).T)
    assert np.abs(corr - np.eye(9)).max() < 5.0 / np.sqrt(DRAWS)


def test_joints_and_angular_velocity_untouched_and_quaternion_unit(state):
    for s in _draws(NoisyEstimator(SIGMA_P, SIGMA_R, SIGMA_V, seed=4), state, 200):
        np.testing.assert_array_equal(s.q[7:], state.q[7:])
        np.testing.assert_array_equal(s.v[3:], state.v[3:])
        assert np.linalg.norm(s.q[3:7]) == pytest.approx(1.0, abs=1e-12)
        assert s.t == state.t and s.feet == state.feet


def test_zero_noise_returns_the_true_state(state):
    for s in _draws(NoisyEstimator(0.0, 0.0, 0.0, seed=5), state, 5):
        np.testing.assert_allclose(s.q, state.q, atol=1e-15)
        np.testing.assert_array_equal(s.v, state.v)


def test_same_seed_same_sequence(state):
    a = _draws(NoisyEstimator(SIGMA_P, SIGMA_R, SIGMA_V, seed=7), state, 20)
    b = _draws(NoisyEstimator(SIGMA_P, SIGMA_R, SIGMA_V, seed=7), state, 20)
    c = _draws(NoisyEstimator(SIGMA_P, SIGMA_R, SIGMA_V, seed=8), state, 20)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x.q, y.q)
        np.testing.assert_array_equal(x.v, y.v)
    assert not np.array_equal(a[0].q, c[0].q)
    assert not np.array_equal(a[0].q, a[1].q)  # a fresh draw every call


def test_make_estimator_of_a_noisy_config(state):
    cfg = EstimatorConfig("noisy", sigma_p=SIGMA_P, sigma_r=SIGMA_R, sigma_v=SIGMA_V, seed=9)
    est = make_estimator(cfg)
    assert isinstance(est, NoisyEstimator)
    assert (est.sigma_p, est.sigma_r, est.sigma_v, est.seed) == (SIGMA_P, SIGMA_R, SIGMA_V, 9)
    ref = NoisyEstimator(SIGMA_P, SIGMA_R, SIGMA_V, seed=9)
    for _ in range(3):
        np.testing.assert_array_equal(est(state).q, ref(state).q)


def test_negative_sigma_rejected():
    with pytest.raises(ValueError, match="non-negative"):
        NoisyEstimator(0.01, -0.1, 0.0)


def test_reference_code_noise_lands_on_pitch_yaw_and_the_first_joint(state):
    """paper_noise: σr on pitch and yaw (not roll) and on q[7] (torsoYaw), as the reference
    code's q[4:7] of Drake's [x, y, z, roll, pitch, yaw, joints] state."""
    from anchorwbc.estimation import ReferenceCodeNoise, quat_to_rpy, rpy_to_quat

    rpy0 = np.array(quat_to_rpy(state.q[3:7]))
    back = rpy_to_quat(*rpy0)
    assert np.allclose(back, state.q[3:7]) or np.allclose(back, -state.q[3:7])
    est = make_estimator(EstimatorConfig("noisy_reference", SIGMA_P, SIGMA_R, SIGMA_V, seed=5))
    assert isinstance(est, ReferenceCodeNoise)
    out = _draws(est, state, 2000)
    d_rpy = np.array([np.array(quat_to_rpy(s.q[3:7])) - rpy0 for s in out])
    np.testing.assert_allclose(d_rpy[:, 0], 0.0, atol=1e-9)  # roll: no noise
    np.testing.assert_allclose(d_rpy[:, 1:].std(axis=0), SIGMA_R, rtol=STD_RTOL)
    d_joint = np.array([s.q[7] - state.q[7] for s in out])
    assert d_joint.std() == pytest.approx(SIGMA_R, rel=STD_RTOL)
    for s in out[:50]:
        np.testing.assert_array_equal(s.q[8:], state.q[8:])
        np.testing.assert_array_equal(s.v[3:], state.v[3:])
    dp = np.array([s.q[0:3] - state.q[0:3] for s in out])
    np.testing.assert_allclose(dp.std(axis=0), SIGMA_P, rtol=STD_RTOL)
