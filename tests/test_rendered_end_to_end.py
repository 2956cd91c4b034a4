"""A rendered flight through the real front end and a back end: V1_01's take-off, rendered into a EuRoC folder in
the test's tmp folder, KLT front end, msckf from static initialization; and the tracking statistics of the real
V1_01_easy_head frames."""

import numpy as np
import pytest

from slamlens.datasets.paths import shared_data_dir

DATA = shared_data_dir(required=False)
needs_data = pytest.mark.skipif(DATA is None, reason="needs the shared EuRoC data (../shared/data)")


@pytest.fixture(scope="module")
def rendered_takeoff(tmp_path_factory):
    from slamlens.sim.euroc_replay import ReplayConfig
    from slamlens.sim.image_replay import RenderConfig, render_euroc_replay_file

    out = tmp_path_factory.mktemp("rendered") / "V1_01_takeoff"
    # 3 s on the floor (static initialization takes the first second), then the first 1.5 s of the climb.
    config = RenderConfig(replay=ReplayConfig(start=1.3, duration=4.5))
    render_euroc_replay_file(out, DATA / "euroc" / "groundtruth" / "V1_01_easy.txt", seed=0, config=config,
                             progress=False)  # fmt: skip
    return out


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
