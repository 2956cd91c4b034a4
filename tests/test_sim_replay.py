"""EuRoC replay: the spline fit, exact synthetic IMU and stereo pixels, the real IMU against ground truth."""

import numpy as np
import pytest

from slamlens import lie
from slamlens.cli.main import main
from slamlens.datasets.euroc import read_euroc
from slamlens.io.stream import Stream
from slamlens.sim.euroc_calibration import euroc_cameras, euroc_imu_noise
from slamlens.sim.euroc_replay import ReplayConfig, simulate_builtin_replay, simulate_euroc_replay
from slamlens.sim.integrate import integrate_imu

CLEAN = dict(imu_noise=False, pixel_sigma=0.0)


def integrate_from(stream, start, stop, shift=0):
    """Integrate the stream's IMU samples start..stop (shifted by ``shift`` samples) from the true state at start."""
    gt, imu = stream.groundtruth_states, stream.imu
    a, b = slice(start, stop + 1), slice(start + shift, stop + 1 + shift)
    return integrate_imu(stream.seconds(imu.t_ns[a]), imu.omega[b], imu.accel[b], lie.quat_to_rot(gt.q_wxyz[start]),
                         gt.v[start], gt.p[start], stream.calibration.gravity, gt.b_g[a], gt.b_a[a])  # fmt: skip


def rotation_error(R, q):
    return np.linalg.norm(lie.so3_log(R.T @ lie.quat_to_rot(q)))


def test_builtin_calibration_is_euroc_yaml(v101_head):
    seq = read_euroc(v101_head)
    for ours, theirs in zip(euroc_cameras(), seq.cameras, strict=True):
        np.testing.assert_array_equal(ours.intrinsics, theirs.intrinsics)
        np.testing.assert_array_equal(ours.distortion, theirs.distortion)
        np.testing.assert_array_equal(ours.T_BC, theirs.T_BC)
    assert euroc_imu_noise() == seq.imu_noise


@pytest.fixture(scope="module")
def clean_v102(tmp_path_factory, data_dir):
    out = tmp_path_factory.mktemp("v102_clean")
    gt = data_dir / "euroc" / "groundtruth" / "V1_02_medium_states.csv"
    simulate_euroc_replay(out, gt, seed=2, config=ReplayConfig(start=20, duration=10, **CLEAN), progress=False)
    return Stream.open(out)


def test_noise_free_synthetic_imu_integrates_to_groundtruth(clean_v102):
    gt = clean_v102.groundtruth_states
    assert len(clean_v102.imu) == 2001 and clean_v102.imu.rate_hz() == pytest.approx(200.0)
    R, v, p = integrate_from(clean_v102, 0, 2000)
    # V1_02_medium, 10 s of its fastest part (|a_m| up to 14 m/s^2, |omega| 1.5 rad/s). Measured with the quintic
    # fit: 3.7e-6 m, 7.6e-7 m/s, 5e-8 rad. Bounds keep a 10x margin (a cubic fit gives 3e-4 m).
    assert np.abs(p - gt.p).max() < 4e-5
    assert np.abs(v - gt.v).max() < 1e-5
    assert max(rotation_error(R[k], gt.q_wxyz[k]) for k in range(0, 2001, 50)) < 5e-7
    # The fit follows the Vicon poses to a fraction of a millimetre / tenth of a degree.
    assert clean_v102.meta["spline_position_rms_m"] < 1e-3 and clean_v102.meta["spline_rotation_rms_rad"] < 3e-3


def reprojection_check(stream):
    ids, xyz = stream.landmarks
    gt = stream.groundtruth_states
    index = {t: k for k, t in enumerate(gt.t_ns.tolist())}
    cams = stream.calibration.cameras
    stereo_seen = 0
    for frame in stream:
        k = index[frame.t_ns]
        R_WB = lie.quat_to_rot(gt.q_wxyz[k])
        for cam, uv_obs in zip(cams, np.moveaxis(frame.uv, 1, 0), strict=True):
            p_C = ((xyz[frame.landmark_ids] - gt.p[k]) @ R_WB - cam.T_BC[:3, 3]) @ cam.T_BC[:3, :3]
            uv, valid = cam.camera().project(p_C)
            seen = np.isfinite(uv_obs[:, 0])
            assert valid[seen].all() and (p_C[seen, 2] > 0).all()
            # Pixels are written with 6 decimals and landmarks with 9 (poses with 15 digits), so the reprojection agrees
            # to about 1e-6 px.
            np.testing.assert_allclose(uv_obs[seen], uv[seen], atol=1e-5)
        stereo_seen += int(frame.seen.all(axis=1).sum())
    return stereo_seen


def test_noise_free_stereo_pixels_reproject_exactly(clean_v102):
    assert len(clean_v102.calibration.cameras) == 2
    assert clean_v102.calibration.cameras[0].distortion_model == "radial-tangential"
    assert reprojection_check(clean_v102) > 100 * len(clean_v102)


def test_builtin_replay_needs_no_data_and_has_100_to_200_landmarks(tmp_path):
    counts = simulate_builtin_replay(tmp_path, seed=1, duration=4.0, config=ReplayConfig(**CLEAN), progress=False)
    stream = Stream.open(tmp_path)
    per_frame = [len(f) for f in stream]
    assert len(stream) == 81 and 100 <= np.mean(per_frame) <= 200 and counts["outliers"] == 0
    reprojection_check(stream)
    R, v, p = integrate_from(stream, 0, len(stream.imu) - 1)
    assert np.abs(p - stream.groundtruth_states.p).max() < 1e-5  # measured ~1e-7 m over 4 s (smooth flight)


def test_real_imu_matches_groundtruth_over_one_second(tmp_path, data_dir, v101_head):
    gt_file = data_dir / "euroc" / "groundtruth" / "V1_01_easy_20hz_states.csv"
    config = ReplayConfig(imu="real", start=5.0, duration=30.0)
    simulate_euroc_replay(tmp_path, gt_file, imu_file=v101_head / "mav0" / "imu0" / "data.csv", config=config,
                          progress=False)  # fmt: skip
    stream = Stream.open(tmp_path)
    real = read_euroc(v101_head).imu
    first = int(np.searchsorted(real.t_ns, stream.imu.t_ns[0]))
    np.testing.assert_array_equal(stream.imu.t_ns, real.t_ns[first:first + len(stream.imu)])  # the recorded samples
    gt = stream.groundtruth_states
    results = {}
    for shift in (0, 10):  # 10 samples = 50 ms: what a time-alignment error would look like
        pos, rot = [], []
        for k0 in range(20, len(stream.imu) - 220, 200):
            R, v, p = integrate_from(stream, k0, k0 + 200, shift)
            pos.append(np.linalg.norm(p[-1] - gt.p[k0 + 200]))
            rot.append(rotation_error(R[-1], gt.q_wxyz[k0 + 200]))
        results[shift] = np.array(pos), np.degrees(rot)
    pos, rot = results[0]
    # Measured over 1 s windows (flying part of V1_01): position median 2.4 cm, max 6 cm; rotation median 0.2 deg,
    # max 0.6 deg: ADIS16448 noise and bias-estimate error. Bounds ~1.5x; a wrong frame or gravity is metres.
    assert np.median(pos) < 0.04 and pos.max() < 0.1
    assert np.median(rot) < 0.35 and rot.max() < 1.0
    assert np.median(results[10][1]) > 3 * np.median(rot)  # a 50 ms shift is clearly detected


def test_mono_outliers_and_determinism(tmp_path):
    config = ReplayConfig(mono=True, outlier_rate=0.1, pixel_sigma=0.0, imu_noise=False)
    counts = simulate_builtin_replay(tmp_path / "a", seed=3, duration=2.0, config=config, progress=False)
    simulate_builtin_replay(tmp_path / "b", seed=3, duration=2.0, config=config, progress=False)
    assert (tmp_path / "a" / "observations.csv").read_bytes() == (tmp_path / "b" / "observations.csv").read_bytes()
    stream = Stream.open(tmp_path / "a")
    assert not stream.calibration.stereo and all(f.uv.shape[1] == 1 for f in stream)
    assert counts["outliers"] / counts["observations"] == pytest.approx(0.1, abs=0.02)


def test_cli_simulators(tmp_path, capsys):
    assert main(["simulate", "torus", "--out", str(tmp_path / "t"), "--duration", "2", "--quiet"]) == 0
    assert main(["simulate", "euroc-replay", "--builtin", "--out", str(tmp_path / "r"), "--duration", "2",
                 "--quiet", "--track-loss", "0.1"]) == 0  # fmt: skip
    assert "wrote" in capsys.readouterr().out
    assert len(Stream.open(tmp_path / "t")) == 21 and len(Stream.open(tmp_path / "r")) == 41
    assert main(["simulate", "euroc-replay", "--builtin", "--imu", "real", "--out", str(tmp_path / "x")]) == 1
    assert "--imu real needs" in capsys.readouterr().err


def test_prior_is_consistent_with_real_biases(clean_v102):
    prior, gt = clean_v102.initial_state, clean_v102.groundtruth_states
    np.testing.assert_allclose(prior.p, gt.p[0], atol=1e-9)
    # V1_02's true biases (from the states CSV) are far from zero; the prior is centred near them instead.
    z_g = (prior.b_g - gt.b_g[0]) / prior.sigma[9:12]
    z_a = (prior.b_a - gt.b_a[0]) / prior.sigma[12:15]
    assert np.abs(np.concatenate([z_g, z_a])).max() < 4.5 and np.abs(gt.b_a[0]).max() > prior.sigma[12]
