"""Forster preintegration: GTSAM cross-check, bias Jacobians, noise propagation, reintegration, exactness on
analytic motion, and the mid-step attitude scheme against Forster's step."""

import gtsam
import numpy as np
import pytest

from euroc_head import mav0
from imu_motion import ConstantRateMotion
from numdiff import central_jacobian
from slamlens.io.calibration import read_euroc_imu_yaml
from slamlens.lie import so3_exp, so3_log
from slamlens.cost import nav_state_storage, split_nav_state
from slamlens.models import GRAVITY, ImuPreintegration, preintegrate


def euroc_imu_yaml():
    return mav0() / "imu0" / "sensor.yaml"

# P2 Table 1 (consumer-grade IMU of the simulation).
P2_TABLE1 = dict(gyro=1.2e-3, accel=8e-3, gyro_rw=2e-5, accel_rw=5.5e-5)


def random_samples(rng, n):
    gyro = rng.normal(0.0, 0.6, (n, 3))
    accel = rng.normal(0.0, 1.5, (n, 3)) + [0.0, 0.0, 9.81]
    return gyro, accel


def gtsam_preintegration(dt, gyro, accel, bg, ba, sigma_g, sigma_a):
    params = gtsam.PreintegrationParams.MakeSharedU(9.81)
    params.setGyroscopeCovariance(sigma_g**2 * np.eye(3))
    params.setAccelerometerCovariance(sigma_a**2 * np.eye(3))
    params.setIntegrationCovariance(np.zeros((3, 3)))
    pim = gtsam.PreintegratedImuMeasurementsManifold(params, gtsam.imuBias.ConstantBias(ba, bg))
    for k in range(len(gyro)):
        pim.integrateMeasurement(accel[k], gyro[k], dt[k])
    return pim


def gtsam_covariance_in_forster_order(pim_gtsam, delta_R):
    """GTSAM's preintMeasCov is (theta, p, v) with dp, dv in the frame of Delta R; ours is (theta, v, p) in frame i."""
    order = [0, 1, 2, 6, 7, 8, 3, 4, 5]
    C = pim_gtsam.preintMeasCov()[np.ix_(order, order)]
    rot = np.eye(9)
    rot[3:6, 3:6] = delta_R
    rot[6:9, 6:9] = delta_R
    return rot @ C @ rot.T


@pytest.mark.parametrize("noise_source", ["euroc", "p2_table1"])
@pytest.mark.parametrize("variable_dt", [False, True])
def test_matches_gtsam_manifold_preintegration(noise_source, variable_dt):
    if noise_source == "euroc":
        noise = read_euroc_imu_yaml(euroc_imu_yaml())
        sigma_g, sigma_a = noise.gyroscope_noise_density, noise.accelerometer_noise_density
    else:
        sigma_g, sigma_a = P2_TABLE1["gyro"], P2_TABLE1["accel"]
    rng = np.random.default_rng(7)
    n = 40
    gyro, accel = random_samples(rng, n)
    dt = rng.uniform(0.003, 0.007, n) if variable_dt else 0.005
    bg, ba = np.array([0.01, -0.02, 0.03]), np.array([0.1, 0.05, -0.1])
    ours = preintegrate(dt, gyro, accel, bg, ba, sigma_g, sigma_a, scheme="euler")  # GTSAM's step
    theirs = gtsam_preintegration(np.broadcast_to(dt, (n,)), gyro, accel, bg, ba, sigma_g, sigma_a)

    assert ours.delta_t == pytest.approx(theirs.deltaTij(), rel=1e-12)
    np.testing.assert_allclose(ours.delta_R, theirs.deltaRij().matrix(), rtol=0, atol=1e-12)
    for a, b in ((ours.delta_v, theirs.deltaVij()), (ours.delta_p, theirs.deltaPij())):
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12)
    C_theirs = gtsam_covariance_in_forster_order(theirs, ours.delta_R)
    # 1e-6 relative to the largest entry: both sides do the same O(n) first-order recursion, so the observed gap
    # is round-off (about 1e-15); the bound leaves room for GTSAM's different operation order.
    assert np.abs(ours.covariance - C_theirs).max() <= 1e-6 * np.abs(C_theirs).max()
    np.testing.assert_allclose(ours.covariance, ours.covariance.T, atol=0)


def test_midpoint_scheme_matches_gtsam_fed_the_mid_attitude_force():
    """The default scheme is GTSAM's step fed each force rotated by half the step, Exp(w dt / 2) (a - b_a) + b_a
    (how slamlens.peers feeds GTSAM): same deltas from an independent implementation."""
    rng = np.random.default_rng(11)
    gyro, accel = random_samples(rng, 40)
    dt = rng.uniform(0.003, 0.007, 40)
    bg, ba = np.array([0.01, -0.02, 0.03]), np.array([0.1, 0.05, -0.1])
    ours = preintegrate(dt, gyro, accel, bg, ba, 1e-3, 1e-2)
    assert ours.scheme == "midpoint"
    rotated = np.array([so3_exp((w - bg) * 0.5 * h) @ (a - ba) + ba for w, a, h in zip(gyro, accel, dt)])
    theirs = gtsam_preintegration(dt, gyro, rotated, bg, ba, 1e-3, 1e-2)
    np.testing.assert_allclose(ours.delta_R, theirs.deltaRij().matrix(), atol=1e-12)
    np.testing.assert_allclose(ours.delta_v, theirs.deltaVij(), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(ours.delta_p, theirs.deltaPij(), rtol=1e-9, atol=1e-12)
    euler = preintegrate(dt, gyro, accel, bg, ba, 1e-3, 1e-2, scheme="euler")
    assert np.abs(euler.delta_v - ours.delta_v).max() > 1e-4  # the schemes differ by far more than round-off


def test_midpoint_scheme_removes_the_first_order_velocity_error():
    """Instantaneous readings of a rotating body (a real IMU), each step fed the mean of its two ends as the
    engine does (estimators/imu_interval.cpp): Forster's step applies that mid-step force at the step's start
    attitude, a velocity error of ~dt^2/2 |w x f| per step; the mid-step attitude leaves an O(dt^3) one."""
    motion = ConstantRateMotion(omega=(0.3, -0.6, 0.9))
    step, T = 0.01, 0.1  # P2's torus: 100 Hz IMU, 10 Hz camera
    ts = np.arange(0.0, T + step / 2, step)
    f = np.array([motion.R(t).T @ (motion.a - GRAVITY) for t in ts])
    gyro, accel = np.tile(motion.omega, (len(ts) - 1, 1)), 0.5 * (f[:-1] + f[1:])
    exact_v = motion.R0.T @ (motion.v(T) - motion.v(0.0) - GRAVITY * T)
    error = {s: np.linalg.norm(preintegrate(step, gyro, accel, np.zeros(3), np.zeros(3), 1e-3, 1e-2,
                                            scheme=s).delta_v - exact_v) for s in ("euler", "midpoint")}  # fmt: skip
    assert error["euler"] > 1e-3  # 10 steps x 0.01^2 / 2 x |w x f| (|f| ~ 10 m/s^2)
    assert error["midpoint"] < 0.01 * error["euler"]


@pytest.mark.parametrize("scheme", ["midpoint", "euler"])
def test_covariance_propagates_each_samples_noise_through_the_deltas(scheme):
    """Sigma = sum_k J_k diag(sigma_g^2 / dt, sigma_a^2 / dt) J_k^T with J_k the derivative of
    (dtheta, dv, dp) w.r.t. sample k's gyro and accel readings, by central differences (Forster eq. 62-63 are
    exactly this first-order propagation)."""
    rng = np.random.default_rng(4)
    n, dt, sg, sa = 12, 0.01, 1.2e-3, 8e-3
    gyro, accel = random_samples(rng, n)
    bg, ba = np.array([0.02, 0.0, -0.01]), np.array([0.05, -0.05, 0.1])
    base = preintegrate(dt, gyro, accel, bg, ba, sg, sa, scheme=scheme)

    def deltas(k, reading):
        g, a = gyro.copy(), accel.copy()
        g[k], a[k] = reading[:3], reading[3:]
        m = preintegrate(dt, g, a, bg, ba, sg, sa, scheme=scheme)
        return np.concatenate([so3_log(base.delta_R.T @ m.delta_R), m.delta_v, m.delta_p])

    Q = np.diag([sg**2 / dt] * 3 + [sa**2 / dt] * 3)
    expected = np.zeros((9, 9))
    for k in range(n):
        J = central_jacobian(lambda r: deltas(k, r), np.concatenate([gyro[k], accel[k]]), eps=1e-6)
        expected += J @ Q @ J.T
    assert np.abs(base.covariance - expected).max() <= 1e-6 * np.abs(expected).max()


@pytest.mark.parametrize("scheme", ["midpoint", "euler"])
def test_bias_jacobians_match_reintegration(scheme):
    """The first-order bias Jacobians equal central differences of full re-integration."""
    rng = np.random.default_rng(3)
    gyro, accel = random_samples(rng, 30)
    bg, ba = np.array([0.02, 0.0, -0.01]), np.array([0.05, -0.05, 0.1])
    base = preintegrate(0.005, gyro, accel, bg, ba, 1e-3, 1e-2, scheme=scheme)

    def deltas(b_g, b_a):
        """(dtheta relative to the base delta_R, delta_v, delta_p) of a re-integration with biases b_g, b_a."""
        m = preintegrate(0.005, gyro, accel, b_g, b_a, 1e-3, 1e-2, scheme=scheme)
        return np.concatenate([so3_log(base.delta_R.T @ m.delta_R), m.delta_v, m.delta_p])

    d_bg = central_jacobian(lambda b: deltas(b, ba), bg, eps=1e-6)
    d_ba = central_jacobian(lambda b: deltas(bg, b), ba, eps=1e-6)
    np.testing.assert_allclose(d_bg[0:3], base.d_R_d_bg, atol=1e-7)
    np.testing.assert_allclose(d_bg[3:6], base.d_v_d_bg, atol=1e-7)
    np.testing.assert_allclose(d_bg[6:9], base.d_p_d_bg, atol=1e-7)
    np.testing.assert_allclose(d_ba[3:6], base.d_v_d_ba, atol=1e-7)
    np.testing.assert_allclose(d_ba[6:9], base.d_p_d_ba, atol=1e-7)


def test_reintegration_replaces_first_order_correction():
    rng = np.random.default_rng(5)
    gyro, accel = random_samples(rng, 40)
    b0g, b0a = np.zeros(3), np.zeros(3)
    b1g, b1a = np.array([0.05, -0.04, 0.03]), np.array([0.3, 0.2, -0.2])
    pim = preintegrate(0.005, gyro, accel, b0g, b0a, 1e-3, 1e-2)
    exact = preintegrate(0.005, gyro, accel, b1g, b1a, 1e-3, 1e-2)
    first_order_error = np.abs(pim.corrected_delta_v(b1g, b1a) - exact.delta_v).max()
    assert first_order_error > 1e-6  # the correction is only first order
    assert not pim.reintegrate_if_far(b1g, b1a, 1.0, 1.0)
    assert pim.reintegrate_if_far(b1g, b1a, 0.01, 0.1)
    np.testing.assert_allclose(pim.delta_v, exact.delta_v, atol=1e-14)
    np.testing.assert_allclose(pim.delta_p, exact.delta_p, atol=1e-14)
    np.testing.assert_allclose(pim.covariance, exact.covariance, atol=1e-18)


@pytest.mark.parametrize("scheme, at", [("midpoint", "mid"), ("euler", "start")])
def test_exact_on_constant_rate_motion(scheme, at):
    motion = ConstantRateMotion()
    bg, ba = np.array([0.01, 0.02, -0.01]), np.array([-0.1, 0.05, 0.2])
    dt, gyro, accel = motion.samples(0.0, 0.5, 0.005, bg, ba, at=at)
    pim = preintegrate(dt, gyro, accel, bg, ba, 1e-3, 1e-2, scheme=scheme)
    R0 = motion.R(0.0)
    g = np.array([0.0, 0.0, -9.81])
    T = pim.delta_t
    np.testing.assert_allclose(pim.delta_R, R0.T @ motion.R(T), atol=1e-12)
    np.testing.assert_allclose(pim.delta_v, R0.T @ (motion.v(T) - motion.v(0) - g * T), atol=1e-12)
    np.testing.assert_allclose(pim.delta_p, R0.T @ (motion.p(T) - motion.p(0) - motion.v(0) * T - 0.5 * g * T * T),
                               atol=1e-12)


def test_rejects_bad_input():
    with pytest.raises(ValueError):
        preintegrate(0.005, np.zeros((3, 3)), np.zeros((2, 3)), np.zeros(3), np.zeros(3), 1e-3, 1e-2)
    with pytest.raises(ValueError):
        preintegrate([0.005, 0.005], np.zeros((3, 3)), np.zeros((3, 3)), np.zeros(3), np.zeros(3), 1e-3, 1e-2)
    with pytest.raises(ValueError):
        preintegrate(-0.005, np.zeros((3, 3)), np.zeros((3, 3)), np.zeros(3), np.zeros(3), 1e-3, 1e-2)


def test_real_euroc_samples_match_gtsam_and_predict():
    """1 s of the real V1_01 IMU stream in flight (timestamps -> per-sample dt), EuRoC noise, against GTSAM,
    including the prediction x_{j|i} (Forster eq. 38) of a NavState."""
    noise = read_euroc_imu_yaml(euroc_imu_yaml())
    data = np.loadtxt(euroc_imu_yaml().parent / "data.csv", delimiter=",", skiprows=1 + 4000, max_rows=201)
    dt = np.diff(data[:, 0]) * 1e-9
    gyro, accel = data[:-1, 1:4], data[:-1, 4:7]
    bg, ba = np.array([-0.002, 0.021, 0.076]), np.array([-0.013, 0.103, 0.093])
    sg, sa = noise.gyroscope_noise_density, noise.accelerometer_noise_density
    ours = preintegrate(dt, gyro, accel, bg, ba, sg, sa, scheme="euler")
    theirs = gtsam_preintegration(dt, gyro, accel, bg, ba, sg, sa)
    assert ours.delta_t == pytest.approx(1.0, abs=1e-3)
    np.testing.assert_allclose(ours.delta_R, theirs.deltaRij().matrix(), atol=1e-12)
    np.testing.assert_allclose(ours.delta_v, theirs.deltaVij(), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(ours.delta_p, theirs.deltaPij(), rtol=1e-9, atol=1e-12)
    C_theirs = gtsam_covariance_in_forster_order(theirs, ours.delta_R)
    assert np.abs(ours.covariance - C_theirs).max() <= 1e-6 * np.abs(C_theirs).max()

    R_i, v_i, p_i = gtsam.Rot3.RzRyRx(0.1, -0.2, 0.3).matrix(), np.array([0.5, -0.2, 0.1]), np.array([1.0, 2.0, 3.0])
    b_est = (bg + 1e-3, ba - 2e-3)  # off the linearization point: exercises the first-order bias correction
    predicted = theirs.predict(gtsam.NavState(gtsam.Rot3(R_i), p_i, v_i), gtsam.imuBias.ConstantBias(b_est[1], b_est[0]))
    mine = ours.predict(nav_state_storage(R_i, v_i, p_i), *b_est)
    R, v, p = split_nav_state(mine)
    np.testing.assert_allclose(R, predicted.attitude().matrix(), atol=1e-12)
    np.testing.assert_allclose(v, predicted.velocity(), atol=1e-10)
    np.testing.assert_allclose(p, predicted.position(), atol=1e-10)


def test_noise_from_euroc_yaml():
    noise = read_euroc_imu_yaml(euroc_imu_yaml())
    # EuRoC ADIS16448 datasheet values in imu0/sensor.yaml.
    assert noise.gyroscope_noise_density == pytest.approx(1.6968e-04)
    assert noise.accelerometer_random_walk == pytest.approx(3.0e-03)
    pim = ImuPreintegration(noise, np.zeros(3), np.zeros(3))
    pim.integrate(0.005, np.zeros(3), np.array([0.0, 0.0, 9.81]))
    np.testing.assert_allclose(np.diag(pim.bias_random_walk_covariance),
                               np.r_[[1.9393e-05**2 * 0.005] * 3, [3.0e-03**2 * 0.005] * 3], rtol=1e-12)


def test_gravity_is_configurable():
    """predict() uses the gravity given: with (near) zero deltas x_{j|i} = (R_i, v_i + g dt, p_i + v_i dt + g dt^2/2)."""
    g = np.array([0.0, 0.0, -9.80665])
    pim = preintegrate(0.01, np.zeros((1, 3)), np.zeros((1, 3)), np.zeros(3), np.zeros(3), 1e-3, 1e-2, gravity=g)
    np.testing.assert_allclose(pim.gravity, g)
    R, v, p = split_nav_state(pim.predict(nav_state_storage(np.eye(3), [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
                                          np.zeros(3), np.zeros(3)))
    np.testing.assert_allclose(v, [1.0, 0.0, -0.0980665], atol=1e-15)
    np.testing.assert_allclose(p, [0.01, 0.0, -0.5 * 9.80665e-4], atol=1e-15)
