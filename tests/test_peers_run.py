"""The GTSAM peers on small streams: near-exact on noise-free data, bounded error on noisy data, stereo,
covariance output, clean failure reports, the prior fallback, and the missing-gtsam message."""

import json

import numpy as np
import pytest

from peer_streams import hover, torus, with_right_camera, without_observations
from slamlens import lie
from slamlens.eval.ate import absolute_trajectory_error
from slamlens.io.run_output import read_run_output
from slamlens.io.stream import Stream
from slamlens.peers import PEER_NAMES, run_peer
from slamlens.peers.gtsam_import import PeerUnavailableError, require_gtsam
from slamlens.peers.prior import PriorUnavailableError

gtsam = pytest.importorskip("gtsam")


@pytest.fixture(scope="module")
def exact_stream(tmp_path_factory):
    """10 s noise-free torus (exact IMU and pixels) started at the exact state."""
    return torus(tmp_path_factory.mktemp("exact"), seed=1, noise=False, exact_prior=True)


@pytest.fixture(scope="module")
def noisy_stream(tmp_path_factory):
    """10 s torus with P2's IMU and 1 px pixel noise and P2's noisy initial velocity."""
    return torus(tmp_path_factory.mktemp("noisy"), seed=3, noise=True)


def errors(run):
    """Per-frame position [m], velocity [m/s] and attitude [rad] errors of a run against its ground truth."""
    gt, est = run.groundtruth, run.states
    k = np.searchsorted(gt.t_ns, est.t_ns)
    assert np.array_equal(gt.t_ns[k], est.t_ns)
    attitude = [np.linalg.norm(lie.so3_log(lie.quat_to_rot(a).T @ lie.quat_to_rot(b)))
                for a, b in zip(gt.q_wxyz[k], est.q_wxyz)]  # fmt: skip
    return np.linalg.norm(gt.p[k] - est.p, axis=1), np.linalg.norm(gt.v[k] - est.v, axis=1), np.array(attitude)


@pytest.mark.parametrize("name", PEER_NAMES)
def test_noise_free_stream_is_recovered_nearly_exactly(name, exact_stream, tmp_path):
    result = run_peer(name, exact_stream, tmp_path / name)
    assert result.ok, result.message
    run = read_run_output(tmp_path / name)
    assert result.frames == len(run.states) == 101
    p_err, v_err, r_err = errors(run)
    # Measured (all three peers): 5.4e-4 m, 1.5e-4 m/s, after 10 s. What remains is the IMU readings' linear
    # interpolation inside each 10 ms step (h^2/8 |a''| ~ 1e-4 m/s^2 on the torus) drifting along the four
    # unobservable directions of mono VIO. Bounds leave ~4x; integrating the specific force at the start
    # attitude (GTSAM's plain step, no half-rotation) gives 4e-2 m here, a frame or sign error metres.
    assert p_err.max() < 2e-3
    assert v_err.max() < 1e-3
    assert r_err.max() < 1e-3
    assert run.covariance is not None and run.info["covariance_chart"] == "traditional_global"
    assert run.covariance.covariance.shape == (101, 15, 15)
    assert run.info["settings"]["prior_source"] == "stream initial_state.yaml"
    # Per-peer relinearization default, recorded as used (the batch smoother has none).
    assert run.info["settings"]["relinearize_skip"] == {"gtsam-isam2": 10, "gtsam-inc-fls": 1}.get(name)
    timing = run.timing
    for key in ("update_seconds", "adapter_seconds", "estimate_seconds", "covariance_seconds", "per_frame_seconds"):
        assert len(timing[key]) == 101
    np.testing.assert_allclose(timing["per_frame_seconds"], np.add(np.add(timing["adapter_seconds"],
                               timing["update_seconds"]), timing["estimate_seconds"]))  # fmt: skip


def test_stereo_stream_uses_the_right_camera(exact_stream, tmp_path):
    stereo = with_right_camera(exact_stream, tmp_path / "stereo")
    mono = run_peer("gtsam-inc-fls", exact_stream, tmp_path / "mono-run")
    both = run_peer("gtsam-inc-fls", stereo, tmp_path / "stereo-run")
    assert mono.ok and both.ok, both.message
    info = lambda d: json.loads((d / "run.json").read_text())["settings"]  # noqa: E731
    # Each stereo observation adds a second projection factor (right camera's T_BC as body_P_sensor).
    added = {name: info(tmp_path / name)["camera_factors_added"] for name in ("mono-run", "stereo-run")}
    assert added["stereo-run"] > 1.5 * added["mono-run"]
    # Measured 3.7e-4 m (mono: 5.4e-4 m): a wrong right extrinsic would pull the estimate centimetres away.
    assert errors(read_run_output(tmp_path / "stereo-run"))[0].max() < 2e-3


@pytest.mark.parametrize("name,landmarks", [(n, "projection") for n in PEER_NAMES] + [("gtsam-inc-fls", "smart")])
def test_noisy_stream_error_is_bounded(name, landmarks, noisy_stream, tmp_path):
    result = run_peer(name, noisy_stream, tmp_path / name, {"landmarks": landmarks})
    assert result.ok, result.message
    p_err, v_err, _ = errors(read_run_output(tmp_path / name))
    # Measured over seeds 1-8 of this 10 s torus: largest position error 0.148 m (iSAM2, Inc. FLS), 0.276 m
    # (Inc. FLS with smart factors); this seed 0.137 m and 0.142 m. The initial velocity alone is off by
    # N(0, 0.05^2) per axis. Bound: ~2x the worst seed.
    assert p_err.max() < {"projection": 0.3, "smart": 0.55}[landmarks]
    assert np.all(np.isfinite(p_err)) and np.all(np.isfinite(v_err))


@pytest.mark.parametrize("name", ["gtsam-isam2", "gtsam-inc-fls"])
def test_three_seconds_without_landmarks_are_bridged_by_the_imu(name, exact_stream, tmp_path):
    """Frames 30-59 see nothing: the smoothers coast on the IMU (the fixed-lag window then holds no landmark at
    all) and pick up new tracks afterwards."""
    stream = without_observations(exact_stream, tmp_path / "gap", range(30, 60))
    result = run_peer(name, stream, tmp_path / "run")
    assert result.ok, result.message
    p_err, _, _ = errors(read_run_output(tmp_path / "run"))
    # Measured 7.8e-4 m (5.4e-4 m without the gap): exact IMU data bridges the gap; bound as for the full stream.
    assert p_err.max() < 2e-3


@pytest.mark.parametrize("name", PEER_NAMES)
def test_ungated_degenerate_tracks_are_reported_as_a_failure(name, tmp_path):
    """A hovering platform never gains parallax: with the gate it runs (IMU + gated landmarks), without it the
    landmarks' depths are unconstrained and GTSAM throws; the run reports the frame and reason, no NaN."""
    stream = hover(tmp_path / "hover")
    gated = run_peer(name, stream, tmp_path / "gated")
    assert gated.ok, gated.message
    ungated = run_peer(name, stream, tmp_path / "ungated", {"min_parallax_deg": 0.0, "min_track_length": 2,
                                                            "min_depth_m": 0.0, "max_depth_m": 1e12})  # fmt: skip
    assert not ungated.ok and ungated.failed_frame == 1
    assert ungated.message.startswith("frame 1 (t = 0.100 s): RuntimeError: Indeterminate linear system")
    run = read_run_output(tmp_path / "ungated")
    assert run.info["status"] == "failed" and run.info["message"] == ungated.message
    assert len(run.states) == 1 and np.all(np.isfinite(run.states.p))


def test_without_initial_state_a_peer_starts_like_the_presets_never_from_groundtruth(exact_stream, tmp_path):
    """No initial_state.yaml and no ground truth (a front-end stream): the stereo torus starts in motion, so the
    peer starts by initialization in motion -- the presets' start_for_stream -- and follows the truth kept aside.
    Measured: ATE 0.7 mm."""
    from slamlens.frontend.initialization import start_for_stream

    stream = with_right_camera(exact_stream, tmp_path / "stereo")
    truth = Stream.open(stream).groundtruth_states
    for name in ("initial_state.yaml", "groundtruth_states.csv", "groundtruth.txt", "landmarks.csv"):
        (stream / name).unlink(missing_ok=True)
    opened = Stream.open(stream)
    assert opened.groundtruth_states is None and opened.initial_state is None
    result = run_peer("gtsam-inc-fls", stream, tmp_path / "run")
    assert result.ok, result.message
    run = read_run_output(tmp_path / "run")
    start = start_for_stream(opened, 0.0)
    assert run.info["settings"]["prior_source"] == start.source
    assert start.source.startswith("initialization in motion")
    ate = absolute_trajectory_error(truth.trajectory(), run.states.trajectory(), align_method="se3")
    assert ate.translation_rmse_m < 5e-3


def test_a_mono_stream_in_motion_without_initial_state_is_refused_with_both_reasons(exact_stream, tmp_path):
    """A mono stream cannot be aligned (no metric odometry) and the torus is not at rest: the refusal names the
    seconds looked at and why each start fails, although the stream holds the ground truth."""
    import shutil

    stream = tmp_path / "no-prior"
    shutil.copytree(exact_stream, stream)
    (stream / "initial_state.yaml").unlink()
    assert (stream / "groundtruth_states.csv").is_file()
    with pytest.raises(PriorUnavailableError, match=r"no initial_state.yaml, and cannot initialize from the first "
                       r"1 s \(t = 0.00-1.00 s\): not at rest \(static initialization: .*\), and no initialization "
                       r"in motion: stereo odometry needs a stereo stream"):  # fmt: skip
        run_peer("gtsam-isam2", stream, tmp_path / "run")


def test_settings_round_trip_through_json():
    from slamlens.peers import PeerSettings

    settings = PeerSettings.from_dict({"huber_px": 1.5, "lag_s": 2.0})
    assert PeerSettings.from_dict(json.loads(json.dumps(settings.to_dict()))) == settings


def test_bad_names_and_settings_raise(exact_stream, tmp_path):
    with pytest.raises(ValueError, match="unknown GTSAM peer 'gtsam-foo'"):
        run_peer("gtsam-foo", exact_stream, tmp_path)
    with pytest.raises(ValueError, match="unknown peer setting"):
        run_peer("gtsam-isam2", exact_stream, tmp_path, {"lag": 2.0})
    with pytest.raises(ValueError, match="'lag_s' must be a finite non-negative number"):
        run_peer("gtsam-isam2", exact_stream, tmp_path, {"lag_s": -1.0})


def test_missing_gtsam_gives_an_install_hint(monkeypatch):
    monkeypatch.setitem(__import__("sys").modules, "gtsam", None)  # makes `import gtsam` raise ImportError
    with pytest.raises(PeerUnavailableError, match=r"pip install 'slamlens\[peers\]'"):
        require_gtsam()


def test_run_spec_adapter_returns_a_json_summary(exact_stream, tmp_path):
    from types import SimpleNamespace

    from slamlens.peers import run_peer_spec

    spec = SimpleNamespace(estimator="gtsam-isam2", input=str(exact_stream), settings={"covariance": False})
    summary = run_peer_spec(spec, tmp_path / "run")
    assert json.loads(json.dumps(summary)) == {"status": "ok", "message": "", "frames": 101, "failed_frame": None}
    assert read_run_output(tmp_path / "run").covariance is None


@pytest.mark.parametrize("name", ["gtsam-isam2", "gtsam-inc-fls"])
def test_smart_factors_recover_the_noise_free_stream_and_survive_degenerate_tracks(name, exact_stream, tmp_path):
    result = run_peer(name, exact_stream, tmp_path / "run", {"landmarks": "smart"})
    assert result.ok, result.message
    run = read_run_output(tmp_path / "run")
    assert run.info["settings"]["camera_factors"].startswith("SmartProjectionRigFactor")
    # Measured 5.4e-4 m (iSAM2), 5.8e-4 m (Inc. FLS): as with projection factors (same IMU-limited drift).
    assert errors(run)[0].max() < 2e-3
    # The hovering platform's zero-parallax tracks give zero factors (ZERO_ON_DEGENERACY), not an exception.
    assert run_peer(name, hover(tmp_path / "hover"), tmp_path / "hover-run", {"landmarks": "smart"}).ok


def test_batch_smoother_refuses_smart_factors(exact_stream, tmp_path):
    with pytest.raises(ValueError, match="gtsam-batch-fls cannot run smart factors"):
        run_peer("gtsam-batch-fls", exact_stream, tmp_path, {"landmarks": "smart"})
    with pytest.raises(ValueError, match="'landmarks' must be one of projection, smart"):
        run_peer("gtsam-isam2", exact_stream, tmp_path, {"landmarks": "points"})
