"""P2's torus simulation: exact IMU (noise off), exact pixels, P2's scene statistics, determinism."""

import numpy as np
import pytest

from slamlens import lie
from slamlens.io.stream import Stream
from slamlens.sim.integrate import integrate_imu
from slamlens.sim.torus import TorusConfig, TorusTrajectory, simulate_torus


@pytest.fixture(scope="module")
def noise_free(tmp_path_factory):
    out = tmp_path_factory.mktemp("torus_clean")
    simulate_torus(out, seed=4, config=TorusConfig(duration=10.0, imu_noise=False, pixel_sigma=0.0), progress=False)
    return Stream.open(out)


def rotation_error(Ra, Rb):
    return np.array([np.linalg.norm(lie.so3_log(a.T @ b)) for a, b in zip(Ra, Rb, strict=True)])


def test_noise_free_imu_integrates_to_groundtruth(noise_free):
    gt = noise_free.groundtruth_states
    imu = noise_free.imu
    np.testing.assert_array_equal(imu.t_ns, gt.t_ns)
    R0 = lie.quat_to_rot(gt.q_wxyz[0])
    R, v, p = integrate_imu(noise_free.seconds(imu.t_ns), imu.omega, imu.accel, R0, gt.v[0], gt.p[0],
                            noise_free.calibration.gravity, gt.b_g, gt.b_a)  # fmt: skip
    R_true = np.array([lie.quat_to_rot(q) for q in gt.q_wxyz])
    # Measured: 8e-7 m, 2e-7 m/s, 5e-9 rad after 10 s (fourth-order RK4 at 100 Hz, |a_m| up to 13 m/s^2, IMU
    # written with 10 significant digits). Bounds keep a 10x margin; a sign, frame or gravity error would be
    # metres, and a half-sample time shift ~1e-2 m.
    assert np.abs(p - gt.p).max() < 1e-5
    assert np.abs(v - gt.v).max() < 3e-6
    assert rotation_error(R, R_true).max() < 1e-7


def test_noise_free_pixels_reproject_exactly(noise_free):
    ids, xyz = noise_free.landmarks
    gt = noise_free.groundtruth_states
    cal = noise_free.calibration.cameras[0]
    camera, R_BC, p_BC = cal.camera(), cal.T_BC[:3, :3], cal.T_BC[:3, 3]
    index = {t: k for k, t in enumerate(gt.t_ns.tolist())}
    checked = 0
    for frame in noise_free:
        k = index[frame.t_ns]
        R_WB = lie.quat_to_rot(gt.q_wxyz[k])
        p_C = ((xyz[frame.landmark_ids] - gt.p[k]) @ R_WB - p_BC) @ R_BC
        uv, valid = camera.project(p_C)
        assert valid.all()
        # Pixels are written with 6 decimals (5e-7 px), poses with 15 significant digits and landmarks with 9 decimals
        # (1e-9 m at >= 1 m depth * 460 px ~ 5e-7 px).
        np.testing.assert_allclose(frame.uv[:, 0], uv, atol=2e-6)
        checked += len(frame)
    assert checked > 3000


def test_torus_speed_and_scene_statistics(tmp_path):
    simulate_torus(tmp_path, seed=1, duration=40.0, progress=False)
    stream = Stream.open(tmp_path)
    gt = stream.groundtruth_states
    speed = np.linalg.norm(gt.v, axis=1)
    # The time scaling makes the mean over a full revolution exactly 2.30 m/s; 40 s is ~2 revolutions.
    assert speed.mean() == pytest.approx(2.30, abs=0.03)
    assert len(stream) == 401 and len(stream.imu) == 4001 and stream.calibration.imu.rate_hz == 100.0
    counts = [len(f) for f in stream]
    assert 39.5 < np.mean(counts) < 41.5  # P2: 40.5 landmarks per image
    ids = np.concatenate([f.landmark_ids for f in stream])
    track_mean = ids.size / np.unique(ids).size
    assert 5.0 < track_mean < 6.8  # P2: 5.8 observations per track
    prior = stream.initial_state
    np.testing.assert_allclose(prior.p, gt.p[0], atol=1e-9)
    assert 0 < np.linalg.norm(prior.v - gt.v[0]) < 0.3 and prior.sigma[3] == 0.05


def test_torus_is_deterministic_for_a_seed(tmp_path):
    for name in ("a", "b"):
        simulate_torus(tmp_path / name, seed=7, duration=3.0, progress=False)
    for file in ("imu.csv", "observations.csv", "groundtruth_states.csv", "initial_state.yaml"):
        assert (tmp_path / "a" / file).read_bytes() == (tmp_path / "b" / file).read_bytes()
    simulate_torus(tmp_path / "c", seed=8, duration=3.0, progress=False)
    assert (tmp_path / "a" / "imu.csv").read_bytes() != (tmp_path / "c" / "imu.csv").read_bytes()


def test_analytic_angular_velocity_matches_finite_differences():
    traj = TorusTrajectory(TorusConfig())
    t = np.array([3.0, 17.2, 101.9])
    h = 1e-5
    kin, plus, minus = traj.kinematics(t), traj.kinematics(t + h), traj.kinematics(t - h)
    for k in range(t.size):
        omega_fd = lie.so3_log(minus.R[k].T @ plus.R[k]) / (2 * h)
        np.testing.assert_allclose(kin.omega[k], omega_fd, atol=1e-8)
        np.testing.assert_allclose(kin.v[k], (plus.p[k] - minus.p[k]) / (2 * h), atol=1e-8)
        np.testing.assert_allclose(kin.a[k], (plus.v[k] - minus.v[k]) / (2 * h), atol=1e-7)


def test_stereo_torus_right_pixels_reproject_exactly(tmp_path):
    config = TorusConfig(duration=2.0, imu_noise=False, pixel_sigma=0.0, stereo_baseline=0.11)
    simulate_torus(tmp_path, seed=4, config=config, progress=False)
    stream = Stream.open(tmp_path)
    left, right = stream.calibration.cameras
    # The right camera is the left one shifted 0.11 m along its own x axis.
    np.testing.assert_allclose(left.T_BC[:3, :3].T @ (right.T_BC[:3, 3] - left.T_BC[:3, 3]), [0.11, 0, 0],
                               atol=1e-12)  # fmt: skip
    ids, xyz = stream.landmarks
    gt = stream.groundtruth_states
    index = {t: k for k, t in enumerate(gt.t_ns.tolist())}
    camera, R_BC, p_BC = right.camera(), right.T_BC[:3, :3], right.T_BC[:3, 3]
    checked = 0
    for frame in stream:
        k = index[frame.t_ns]
        seen = frame.seen[:, 1]
        p_C = ((xyz[frame.landmark_ids[seen]] - gt.p[k]) @ lie.quat_to_rot(gt.q_wxyz[k]) - p_BC) @ R_BC
        uv, valid = camera.project(p_C)
        assert valid.all()
        np.testing.assert_allclose(frame.uv[seen, 1], uv, atol=2e-6)
        checked += int(seen.sum())
    assert checked > 500
