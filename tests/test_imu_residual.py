"""IMU residual block: Jacobians vs central differences for every convention x chart combination, zero on
noise-free motion in every convention, P2 eq. 24's state-independent right-invariant transition, and Forster's
body-frame error: its formula, its weight and its invariance under the unobservable directions."""

import itertools

import numpy as np
import pytest

from imu_motion import ConstantRateMotion
from slamlens.lie import so3_exp, so3_hat, so3_log
from slamlens.cost import nav_state_storage
from slamlens.models import ImuResidual, preintegrate

CONVENTIONS = ["traditional", "right_invariant", "body"]
CHARTS = ["traditional_global", "traditional_local", "right_invariant"]
BIAS = "traditional_global"  # biases are additive whatever the name


def random_nav_state(rng):
    return nav_state_storage(so3_exp(rng.normal(0, 1.0, 3)), rng.normal(0, 2.0, 3), rng.normal(0, 5.0, 3))


def relative_gap(a, b):
    return np.abs(a - b).max() / max(np.abs(b).max(), 1.0)


@pytest.fixture(scope="module")
def window():
    rng = np.random.default_rng(11)
    gyro = rng.normal(0, 0.5, (40, 3))
    accel = rng.normal(0, 1.0, (40, 3)) + [0, 0, 9.81]
    bg, ba = np.array([0.01, -0.02, 0.005]), np.array([0.05, 0.02, -0.03])
    pim = preintegrate(0.005, gyro, accel, bg, ba, 1.7e-3, 2e-2, 2e-5, 3e-3)
    x_i, x_j = random_nav_state(rng), random_nav_state(rng)
    b_i = np.concatenate([bg, ba]) + rng.normal(0, 0.01, 6)  # away from the linearization point
    b_j = b_i + rng.normal(0, 0.01, 6)
    return pim, [x_i, b_i, x_j, b_j]


@pytest.mark.parametrize("convention", CONVENTIONS)
@pytest.mark.parametrize("chart_i,chart_j", list(itertools.product(CHARTS, CHARTS)))
def test_exact_jacobians_match_numerical(window, convention, chart_i, chart_j):
    pim, values = window
    block = ImuResidual(pim, convention, "exact", values[0])
    charts = [chart_i, BIAS, chart_j, BIAS]
    r, analytic = block.evaluate(values, charts)
    assert r.shape == (15,) and np.linalg.norm(r) > 1.0  # far from zero: the exact A_j, A_{j|i} matter
    numerical = block.numerical_jacobians(values, charts, 1e-6)
    for k, (a, n) in enumerate(zip(analytic, numerical)):
        # Central differences with eps = 1e-6 on whitened residuals of size ~1e3: truncation ~ eps^2 and
        # round-off ~ 1e-16 |r| / eps stay below 1e-7 of the largest entry; observed ~1e-9.
        assert relative_gap(a, n) < 1e-6, f"variable {k}"


@pytest.mark.parametrize("convention", CONVENTIONS)
@pytest.mark.parametrize("chart", CHARTS)
def test_identity_approximation_is_exact_at_zero_residual(window, convention, chart):
    """P2 eq. 25 replaces A_j, A_{j|i} by +-I; that is exact where the residual vanishes, and only there."""
    pim, values = window
    x_i, b_i, _, _ = values
    x_j = pim.predict(x_i, b_i[:3], b_i[3:])
    at_zero = [x_i, b_i, x_j, b_i]
    charts = [chart, BIAS, chart, BIAS]
    approx = ImuResidual(pim, convention, "identity", x_i)
    r, J_approx = approx.evaluate(at_zero, charts)
    assert np.abs(r).max() < 1e-9
    for a, n in zip(J_approx, approx.numerical_jacobians(at_zero, charts, 1e-6)):
        assert relative_gap(a, n) < 1e-6
    _, J_far = approx.evaluate(values, charts)
    _, J_exact_far = ImuResidual(pim, convention, "exact", x_i).evaluate(values, charts)
    assert relative_gap(J_far[2], J_exact_far[2]) > 1e-3


@pytest.mark.parametrize("convention", CONVENTIONS)
def test_zero_on_noise_free_motion(convention):
    motion = ConstantRateMotion(R0=so3_exp([0.2, -0.1, 0.7]), p0=[1.0, 2.0, 3.0])
    bg, ba = np.array([0.01, 0.02, -0.01]), np.array([-0.1, 0.05, 0.2])
    b = np.concatenate([bg, ba])
    t_i, t_j = 0.3, 0.8
    dt, gyro, accel = motion.samples(t_i, t_j, 0.005, bg, ba)
    pim = preintegrate(dt, gyro, accel, bg, ba, 1.7e-4, 2e-3, 2e-5, 3e-3)
    x_i, x_j = motion.nav_state(t_i), motion.nav_state(t_j)
    block = ImuResidual(pim, convention, "exact", x_i)
    r, _ = block.evaluate([x_i, b, x_j, b], ["traditional_global", BIAS, "right_invariant", BIAS])
    # Whitened (sqrt information ~ 1e4 here): 1e-7 whitened is ~1e-11 in metres, round-off of the sums.
    assert np.abs(r).max() < 1e-7

    # A bias estimate off the linearization point: first-order correction leaves an O(db^2) residual,
    # re-integration at the new point removes it.
    pim_off = preintegrate(dt, gyro, accel, bg + 0.02, ba - 0.1, 1.7e-4, 2e-3, 2e-5, 3e-3)
    off = ImuResidual(pim_off, convention, "exact", x_i)
    r_off, _ = off.evaluate([x_i, b, x_j, b], ["traditional_global", BIAS, "traditional_global", BIAS])
    assert np.abs(r_off).max() > 1e-6
    assert off.reintegrate_if_far(b, 1e-3, 1e-3)
    r_re, _ = off.evaluate([x_i, b, x_j, b], ["traditional_global", BIAS, "traditional_global", BIAS])
    assert np.abs(r_re).max() < 1e-7


def test_right_invariant_transition_is_state_independent(window):
    """With the RI chart, d x_{j|i} / d x_i = A_{j|i}^{-1} J_i is P2 eq. 24's Phi_pi for any state."""
    pim, _ = window
    rng = np.random.default_rng(2)
    b = np.concatenate([pim.bias_gyro, pim.bias_accel])
    T = pim.delta_t
    g = np.array([0.0, 0.0, -9.81])
    expected = np.eye(9)
    expected[3:6, 0:3] = so3_hat(g) * T
    expected[6:9, 0:3] = so3_hat(g) * T * T / 2
    expected[6:9, 3:6] = np.eye(3) * T
    for _ in range(3):
        x_i = random_nav_state(rng)
        x_j = pim.predict(x_i, b[:3], b[3:])
        block = ImuResidual(pim, "right_invariant", "identity", x_i)
        _, J = block.evaluate([x_i, b, x_j, b], ["right_invariant", BIAS, "right_invariant", BIAS])
        Phi = -np.linalg.solve(block.sqrt_information_nav, J[0][:9])
        np.testing.assert_allclose(Phi, expected, atol=1e-9)


def test_weight_is_inverse_covariance(window):
    pim, values = window
    block = ImuResidual(pim, "traditional", "exact", values[0])
    L = block.sqrt_information_nav
    R_i = values[0][:9].reshape(3, 3, order="F")
    R_pred = R_i @ pim.delta_R
    G = np.zeros((9, 9))
    G[0:3, 0:3], G[3:6, 3:6], G[6:9, 6:9] = R_pred, R_i, R_i
    np.testing.assert_allclose(L.T @ L @ (G @ pim.covariance @ G.T), np.eye(9), atol=1e-8)
    np.testing.assert_allclose(block.sqrt_information_bias**-2, np.diag(pim.bias_random_walk_covariance), rtol=1e-12)


def test_body_error_is_forsters_residual(window):
    """Forster et al. 2017 eq. 45 written out from the corrected deltas, weighted by the preintegration's own
    covariance (no state-dependent frame change, unlike the world-frame errors' frozen weight)."""
    pim, (x_i, b_i, x_j, b_j) = window
    R = lambda x: x[:9].reshape(3, 3, order="F")  # noqa: E731  (storage R column-major, v, p)
    v, p = (lambda x: x[9:12]), (lambda x: x[12:15])
    bg, ba = b_i[:3], b_i[3:]
    T, g = pim.delta_t, pim.gravity
    e = np.concatenate([
        so3_log(pim.corrected_delta_R(bg).T @ R(x_i).T @ R(x_j)),
        R(x_i).T @ (v(x_j) - v(x_i) - g * T) - pim.corrected_delta_v(bg, ba),
        R(x_i).T @ (p(x_j) - p(x_i) - v(x_i) * T - g * T * T / 2) - pim.corrected_delta_p(bg, ba),
    ])
    block = ImuResidual(pim, "body", "exact", x_i)
    L = block.sqrt_information_nav
    np.testing.assert_allclose(L.T @ L @ pim.covariance, np.eye(9), atol=1e-8)
    r, _ = block.evaluate([x_i, b_i, x_j, b_j], ["traditional_global", BIAS, "traditional_global", BIAS])
    np.testing.assert_allclose(r[:9], L @ e, rtol=1e-9, atol=1e-9 * np.abs(L @ e).max())


def change_of_world_frame(x, R_yaw, shift):
    """The state seen from a world frame turned about gravity by R_yaw and shifted (P2 eq. 28)."""
    return nav_state_storage(R_yaw @ x[:9].reshape(3, 3, order="F"), R_yaw @ x[9:12], R_yaw @ x[12:15] + shift)


@pytest.mark.parametrize("convention,invariant", [("body", True), ("traditional", False), ("right_invariant", False)])
def test_only_the_body_error_is_invariant_under_a_change_of_world_frame(window, convention, invariant):
    """Away from zero (the fixture's residual is large) the world-frame errors only rotate with the world frame,
    and their frozen weight does not, so the cost changes; the body error does not move at all. That is why
    J N = 0 holds for it at any point (tests/test_vio_nullspace.py), where first-estimate Jacobians evaluate."""
    pim, (x_i, b_i, x_j, b_j) = window
    R_yaw, shift = so3_exp([0.0, 0.0, 0.7]), np.array([3.0, -1.0, 2.0])
    block = ImuResidual(pim, convention, "exact", x_i)
    charts = ["traditional_global", BIAS, "traditional_global", BIAS]
    r, _ = block.evaluate([x_i, b_i, x_j, b_j], charts)
    moved = [change_of_world_frame(x_i, R_yaw, shift), b_i, change_of_world_frame(x_j, R_yaw, shift), b_j]
    r_moved, _ = block.evaluate(moved, charts)
    gap = np.abs(np.linalg.norm(r_moved) - np.linalg.norm(r)) / np.linalg.norm(r)
    if invariant:
        np.testing.assert_allclose(r_moved, r, rtol=1e-9, atol=1e-9 * np.abs(r).max())
    else:
        assert gap > 1e-3  # the cost itself changes
