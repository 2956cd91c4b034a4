"""Rendered flights through the real front end and the back ends: V1_01's take-off (at rest first), rendered into a
EuRoC folder in the test's tmp folder, KLT front end, msckf and the GTSAM Inc. FLS from static initialization; 3 s
of V1_02 rendered in flight, msckf from initialization in motion; and the tracking statistics of the real
V1_01_easy_head frames."""

import os
import shutil

import numpy as np
import pytest

from slamlens.cli.main import main

from slamlens.datasets.paths import shared_data_dir

DATA = shared_data_dir(required=False)
needs_data = pytest.mark.skipif(DATA is None, reason="needs the shared EuRoC data (../shared/data)")


def _render(tmp_path_factory, name, groundtruth, start, duration):
    """A EuRoC folder rendered along ``groundtruth`` (seed 0) from ``start`` for ``duration`` seconds."""
    from slamlens.sim.euroc_replay import ReplayConfig
    from slamlens.sim.image_replay import RenderConfig, render_euroc_replay_file

    out = tmp_path_factory.mktemp("rendered") / name
    config = RenderConfig(replay=ReplayConfig(start=start, duration=duration))
    render_euroc_replay_file(out, DATA / "euroc" / "groundtruth" / groundtruth, seed=0, config=config, progress=False)
    return out


@pytest.fixture(scope="module")
def rendered_takeoff(tmp_path_factory):
    """3 s on the floor (static initialization takes the first second), then the first 1.5 s of the climb."""
    return _render(tmp_path_factory, "V1_01_takeoff", "V1_01_easy.txt", start=1.3, duration=4.5)


@pytest.fixture(scope="module")
def rendered_in_flight(tmp_path_factory):
    """3 s of V1_02_medium from 20 s: in flight at 1.1 m/s (measured), gently enough that the IMU alone looks static."""
    return _render(tmp_path_factory, "V1_02_in_flight", "V1_02_medium.txt", start=20.0, duration=3.0)


def _ate(folder, run_dir):
    """ATE of a run against a rendered folder's true states (``mav0/state_groundtruth_estimate0``)."""
    from slamlens.eval.ate import absolute_trajectory_error
    from slamlens.io.run_output import read_run_output
    from slamlens.io.states import read_groundtruth

    truth = read_groundtruth(folder / "mav0" / "state_groundtruth_estimate0" / "data.csv")
    run = read_run_output(run_dir)
    return absolute_trajectory_error(truth.trajectory(), run.states.trajectory(), align_method="se3")


@needs_data
def test_rendered_flight_through_frontend_and_msckf(rendered_takeoff, tmp_path):
    from slamlens.estimators.runner import run_stream
    from slamlens.eval.ate import absolute_trajectory_error
    from slamlens.eval.track_accuracy import tracking_statistics
    from slamlens.frontend import run_frontend
    from slamlens.io.run_output import read_run_output
    from slamlens.io.stream import Stream

    fe = run_frontend(rendered_takeoff, tmp_path / "stream", tracker="klt")
    assert not fe.skipped
    stats = tracking_statistics(fe.stream_path, rendered_takeoff)
    assert stats["stereo_matches_min"] > 100
    assert stats["left_outlier_rate"] < 0.05 and stats["left_sigma_px"] < 1.0
    result = run_stream(fe.stream_path, tmp_path / "run", "msckf", progress=False)
    assert not result.failure and result.start_source.startswith("static initialization")
    run = read_run_output(tmp_path / "run")
    truth = Stream.open(fe.stream_path).groundtruth_states
    moved = np.linalg.norm(np.diff(truth.p, axis=0), axis=1).sum()
    assert moved > 0.2  # the climb is in the window
    ate = absolute_trajectory_error(truth.trajectory(), run.states.trajectory(), align_method="se3")
    assert ate.translation_rmse_m < 0.05, f"ATE {ate.translation_rmse_m:.3f} m over a {moved:.2f} m flight"


@needs_data
def test_tracking_statistics_of_the_real_frames(tmp_path):
    """The 95 real V1_01 frames (static vehicle, rotors running): KLT keeps its corners for the whole sequence
    with sub-pixel stereo residuals; BRISK re-detects hundreds of stereo matches per frame."""
    from slamlens.eval.track_accuracy import tracking_statistics
    from slamlens.frontend import run_frontend

    real = DATA / "euroc" / "V1_01_easy_head"
    klt = tracking_statistics(run_frontend(real, tmp_path / "klt", tracker="klt", max_frames=40).stream_path)
    assert klt["frames"] == 40 and klt["stereo_matches_min"] > 120
    assert klt["track_length_median"] >= 35 and klt["epipolar_px_median"] < 0.5
    assert "left_error_px_median" not in klt  # no scene truth for real images
    brisk = tracking_statistics(run_frontend(real, tmp_path / "brisk", tracker="brisk", max_frames=10).stream_path)
    assert brisk["stereo_matches_mean"] > 300 and brisk["track_length_median"] < klt["track_length_median"]


@needs_data
def test_gtsam_peer_starts_on_the_image_folder_at_rest_without_ground_truth(rendered_takeoff, tmp_path):
    """`slamlens run FOLDER --estimator gtsam-inc-fls` on the rendered take-off with its ground truth removed: the
    peer starts by the presets' static initialization (the images confirm the rest) and follows the flight.
    Measured: ATE 0.3 mm."""
    from slamlens.io.run_output import read_run_output

    folder = tmp_path / "no_truth"
    shutil.copytree(rendered_takeoff, folder, copy_function=os.link)  # hard links: no copy of the images
    shutil.rmtree(folder / "mav0" / "state_groundtruth_estimate0")
    code = main(["run", str(folder), "--estimator", "gtsam-inc-fls", "--tracker", "klt", "--out",
                 str(tmp_path / "run"), "--cache", str(tmp_path / "cache"), "--no-progress"])  # fmt: skip
    assert code == 0
    run = read_run_output(tmp_path / "run")
    assert run.info["status"] == "ok" and run.groundtruth is None
    source = run.info["settings"]["prior_source"]
    assert source.startswith("static initialization") and "images at rest" in source
    stream = next((tmp_path / "cache").glob("no_truth-klt-*"))
    assert not list(stream.glob("groundtruth*"))
    ate = _ate(rendered_takeoff, tmp_path / "run")
    assert ate.translation_rmse_m < 0.05, f"ATE {ate.translation_rmse_m:.3f} m"


@needs_data
def test_rendered_flight_started_in_motion_initializes_from_its_first_second(rendered_in_flight, tmp_path):
    """In flight at constant velocity the IMU alone passes the static check (its v = 0 start gave msckf 16 cm of
    ATE over these 3 s); the stereo odometry sees the motion, so the run starts in motion and tracks the flight.
    Measured: msckf ATE 3.8 mm; the start's velocity 0.6 mm/s and its tilt 0.19 deg from the truth."""
    from slamlens import lie
    from slamlens.estimators.runner import run_stream
    from slamlens.frontend import run_frontend
    from slamlens.frontend.initialization import start_for_stream, start_static
    from slamlens.io.stream import Stream

    stream_path = run_frontend(rendered_in_flight, tmp_path / "stream", tracker="klt").stream_path
    stream = Stream.open(stream_path)
    t_first = stream.seconds(stream.frame_times_ns[0])
    start_static(stream.seconds(stream.imu.t_ns), stream.imu.omega, stream.imu.accel, t_first)  # does not refuse
    start = start_for_stream(stream, t_first)
    assert start.source.startswith("initialization in motion")
    truth = stream.groundtruth_states
    k = int(np.searchsorted(truth.t_ns, stream.frame_times_ns[0]))
    R_true = lie.quat_to_rot(truth.q_wxyz[k])
    speed_error = np.linalg.norm(start.R.T @ start.v - R_true.T @ truth.v[k])  # in the body frame: no yaw gauge
    assert np.linalg.norm(truth.v[k]) > 1.0 and speed_error < 0.05
    tilt_error = np.arccos(np.clip((start.R.T @ [0, 0, 1]) @ (R_true.T @ [0, 0, 1]), -1, 1))
    assert np.degrees(tilt_error) < 1.0  # up to |b_a| / g: the accelerometer bias is not estimated
    result = run_stream(stream_path, tmp_path / "run", "msckf", progress=False)
    assert not result.failure and result.start_source == start.source
    ate = _ate(rendered_in_flight, tmp_path / "run")
    assert ate.translation_rmse_m < 0.02, f"ATE {ate.translation_rmse_m:.3f} m"
