"""Both front ends on the real shared EuRoC images (V1_01_easy, first frames; the vehicle sits on the floor
with its rotors running, so the camera is static up to vibration).

Bounds are measured on the first 20 frames (``/tmp`` runs of ``run_frontend(..., max_frames=20)``, Dec 2026,
OpenCV 4.14; KLT with its 11 px window and global histogram equalization) and set with a margin, so a regression in detection, matching or tracking trips them while
harmless changes (OpenCV version, thread timing) do not:

| quantity (20 frames)                 | BRISK measured | bound | KLT measured | bound |
|--------------------------------------|----------------|-------|--------------|-------|
| stereo matches per frame, min        | 482            | 350   | 189          | 110   |
| epipolar inlier ratio, mean          | 0.84           | 0.70  | 0.96         | 0.90  |
| epipolar residual of written pairs   | med 0.28, max 2.00 | <= 2.0 (the threshold), median < 0.5 | med 0.13, max 1.96 | same |
| survival frame to frame, mean        | 0.75           | 0.60  | 0.99         | 0.95  |
| tracks seen in all 20 frames         | 135            | 80    | 185          | 110   |
| VO translation over the run          | 2.5 mm         | 2 cm  | 1.1 mm       | 2 cm  |
"""

import numpy as np
import pytest

from slamlens.frontend.run import run_frontend
from slamlens.frontend.settings import FrontendSettings
from slamlens.frontend.stereo_geometry import epipolar_error_px, rays
from slamlens.io.calibration import stereo_rig
from slamlens.io.stream import Stream
from slamlens.lie import so3_log

FRAMES = 20
BOUNDS = {
    "brisk": dict(stereo_min=350, inlier_ratio=0.70, survival=0.60, full_tracks=80),
    "klt": dict(stereo_min=110, inlier_ratio=0.90, survival=0.95, full_tracks=110),
}


@pytest.fixture(scope="session", params=["brisk", "klt"])
def real_run(request, v101_head, tmp_path_factory):
    if not (v101_head / "mav0").is_dir():
        pytest.skip("V1_01_easy_head not in the shared data")
    out = tmp_path_factory.mktemp(f"stream_{request.param}")
    return run_frontend(v101_head, out, tracker=request.param, max_frames=FRAMES)


def test_stream_is_complete_and_readable(real_run):
    stream = Stream.open(real_run.stream_path)
    assert len(stream) == FRAMES and stream.calibration.stereo
    assert stream.meta["tracker"] == real_run.tracker and stream.meta["frames_used"] == FRAMES
    # The four cam1 images without a cam0 partner are reported, nothing else is skipped.
    assert len(real_run.skipped) == 4 and all("cam1" in reason for _, reason in real_run.skipped)
    frames = list(stream)
    # IMU samples (200 Hz) arrive between frames (20 Hz): 10 per frame after the first.
    assert all(len(f.imu) in (9, 10, 11) for f in frames[1:])
    # Every frame's ids and pixels are the ones the front end produced, and the two-way lookup agrees.
    for f in frames:
        np.testing.assert_array_equal(np.sort(f.landmark_ids), np.sort(real_run.landmarks.landmarks_seen_in(f.index)))
        for lid in f.landmark_ids[:5]:
            assert f.index in real_run.landmarks.frames_seeing(lid)


def test_stereo_matches_and_epipolar_residuals(real_run):
    b = BOUNDS[real_run.tracker]
    settings = FrontendSettings()
    assert min(s.stereo_matches for s in real_run.stats) >= b["stereo_min"]
    assert np.mean([s.epipolar_inlier_ratio for s in real_run.stats]) >= b["inlier_ratio"]
    # Recompute the residual of every stereo observation from the stream alone (its calibration.yaml).
    stream = Stream.open(real_run.stream_path)
    rig = stereo_rig(*stream.calibration.cameras)
    residuals = []
    for f in stream:
        m = f.seen.all(axis=1)
        residuals.append(epipolar_error_px(rig, rays(rig.left, f.uv[m, 0]), rays(rig.right, f.uv[m, 1])))
        assert np.all((f.uv[:, 0] >= 0) & (f.uv[:, 0] <= [751, 479]))
    residuals = np.concatenate(residuals)
    assert residuals.max() <= settings.max_epipolar_px + 1e-6  # written at 1e-6 px precision
    assert np.median(residuals) < 0.5


def test_tracks_survive_on_the_static_vehicle(real_run):
    b = BOUNDS[real_run.tracker]
    survival = [s.survival for s in real_run.stats[1:]]
    assert np.mean(survival) >= b["survival"]
    assert all(s.tracked > 0 and s.motion_check == "pnp-ransac" for s in real_run.stats[1:])
    assert np.sum(real_run.track_lengths == FRAMES) >= b["full_tracks"]
    assert real_run.summary["track_length_max"] == FRAMES


def test_visual_odometry_stays_put_on_the_static_vehicle(real_run):
    # The vehicle does not move before take-off (~5 s): the PnP pose chain must stay within 2 cm and 1 degree.
    for T in real_run.poses:
        assert np.linalg.norm(T[:3, 3]) < 0.02
        assert np.degrees(np.linalg.norm(so3_log(T[:3, :3]))) < 1.0


@pytest.fixture(scope="module")
def first_pair(v101_head):
    from slamlens.datasets.euroc import read_euroc
    from slamlens.frontend.images import load_stereo_pair

    if not (v101_head / "mav0").is_dir():
        pytest.skip("V1_01_easy_head not in the shared data")
    sequence = read_euroc(v101_head)
    rig = stereo_rig(*sequence.cameras)
    return rig, load_stereo_pair(sequence.images.left[0], sequence.images.right[0], rig, 2.0)


def test_klt_new_corners_keep_their_distance_from_tracked_ones(first_pair):
    from slamlens.frontend.klt_tracker import KltTracker

    rig, (left, _) = first_pair
    settings = FrontendSettings()
    corners = KltTracker(rig, settings).detect(left, np.empty((0, 2)))
    # Keep the corners outside the image's middle third: the cells there are searched again, next to them.
    middle = (corners[:, 0] > 250) & (corners[:, 0] < 500)
    tracked = corners[~middle]
    new = KltTracker(rig, settings).detect(left, tracked)
    assert len(new) >= 0.5 * middle.sum()
    gaps = np.linalg.norm(new[:, None, :] - tracked[None, :, :], axis=2).min(axis=1)
    assert gaps.min() >= settings.klt_min_distance_px - 1.0  # the mask's circles are drawn at rounded pixels


@pytest.mark.parametrize("overrides", [[], ["klt_window=15", "klt_stereo_levels=3", "klt_back_levels=1"]])
def test_klt_stereo_flow_agrees_whatever_the_levels(first_pair, overrides):
    """A track's left -> right flow starts at its last disparity and searches fewer pyramid levels than a new
    corner's; on the static first frames both must land on the same right pixels as the full search."""
    from slamlens.frontend.klt_tracker import KltTracker

    rig, (left, right) = first_pair
    settings = FrontendSettings().with_overrides(overrides)
    tracker = KltTracker(rig, settings)
    first = tracker.process(0, left, right)
    second = tracker.process(50_000_000, left, right)
    same = np.isin(second.landmark_ids, first.landmark_ids)
    assert same.mean() > 0.95
    by_id = {int(i): k for k, i in enumerate(first.landmark_ids)}
    rows = [by_id[int(i)] for i in second.landmark_ids[same]]
    stereo = np.isfinite(second.uv_right[same, 0]) & np.isfinite(first.uv_right[rows, 0])
    assert stereo.mean() > 0.9
    # LK stops at 0.01 px steps or 10 iterations, so a corner that had not converged may move a little.
    moved = np.linalg.norm(second.uv_right[same][stereo] - first.uv_right[rows][stereo], axis=1)
    assert np.mean(moved < 0.1) > 0.98 and moved.max() < 1.0


def test_klt_equalization_is_one_of_the_named_ones(first_pair):
    from slamlens.frontend.klt_tracker import KltTracker

    rig, (left, right) = first_pair
    with pytest.raises(ValueError, match="klt_equalization=local: expected one of global, clahe, none"):
        FrontendSettings().with_overrides(["klt_equalization=local"])
    with pytest.raises(ValueError, match="klt_equalization=local: expected one of global, clahe, none"):
        FrontendSettings(klt_equalization="local")
    # The two cameras differ in exposure: any equalization finds far more stereo matches than none.
    stereo = {}
    for mode in ("global", "clahe", "none"):
        tracker = KltTracker(rig, FrontendSettings(klt_equalization=mode))
        stereo[mode] = tracker.process(0, left, right).stats.stereo_matches
    assert min(stereo["global"], stereo["clahe"]) > 1.5 * stereo["none"], stereo
