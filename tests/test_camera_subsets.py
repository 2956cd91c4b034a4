"""Observations by any subset of the cameras (stream format 2): right-only observations reach the engine and
the GTSAM peers through the right camera's extrinsics; a rig of three cameras runs."""

import dataclasses
import itertools

import numpy as np
import pytest

from estimator_streams import run_ate
from slamlens.estimators.runner import engine_for, run_stream, step_engine
from slamlens.io.stream import Stream, StreamWriter


def rewritten(source, out, pixels, cameras=None):
    """A copy of stream ``source`` whose frames carry ``pixels(frame) -> (ids, uv (N, C, 2))``."""
    stream = Stream.open(source)
    calibration = stream.calibration
    if cameras is not None:
        calibration = dataclasses.replace(calibration, cameras=cameras(calibration.cameras))
    with StreamWriter(out, calibration, source="test: camera subsets", meta=stream.meta) as w:
        w.add_imu(stream.imu.t_ns, stream.imu.omega, stream.imu.accel)
        for frame in stream:
            ids, uv = pixels(frame)
            w.add_frame(frame.t_ns, ids, uv)
        w.set_groundtruth(stream.groundtruth_states)
        w.set_initial_state(stream.initial_state)
    return out


def odd_right_only(frame):
    """Odd landmark ids lose their left pixel (those the right camera sees stay, right-only)."""
    uv = frame.uv.copy()
    uv[frame.landmark_ids % 2 == 1, 0] = np.nan
    keep = np.isfinite(uv[:, :, 0]).any(axis=1)
    return frame.landmark_ids[keep], uv[keep]


def odd_removed(frame):
    keep = frame.landmark_ids % 2 == 0
    return frame.landmark_ids[keep], frame.uv[keep]


def used_per_frame(stream_dir, preset, frames=40):
    stream = Stream.open(stream_dir)
    engine = engine_for(stream, preset)
    return np.array([step_engine(engine, stream, f)[0].landmarks_used for f in itertools.islice(stream, frames)])


@pytest.mark.parametrize("preset, bound_m", [("fls", 1.5e-3), ("msckf", 5e-3)])
def test_right_only_observations_are_used_through_the_right_camera(clean_replay, tmp_path, preset, bound_m):
    right_only = rewritten(clean_replay, tmp_path / "right_only", odd_right_only)
    removed = rewritten(clean_replay, tmp_path / "removed", odd_removed)
    pixels = [f.seen for f in Stream.open(right_only)]
    assert sum(int((~s[:, 0] & s[:, 1]).sum()) for s in pixels) > 500  # many right-only observations
    # Noise-free: pixels through the wrong camera's extrinsics (the left's: 11 cm away) would cost centimetres.
    assert run_stream(right_only, tmp_path / "run", preset, progress=False).failure == ""
    ate, _ = run_ate(tmp_path / "run")
    assert ate.translation_rmse_m < bound_m, ate.translation_rmse_m
    # ... and they are used: more landmarks than with those observations removed.
    assert used_per_frame(right_only, preset).sum() > used_per_frame(removed, preset).sum()


def test_a_three_camera_rig_runs_and_uses_the_third_camera(clean_replay, tmp_path):
    """A third camera identical to the right one, seeing what the right one sees: 6-row residuals."""

    def with_third(frame):
        return frame.landmark_ids, np.concatenate([frame.uv, frame.uv[:, 1:2]], axis=1)

    three = rewritten(clean_replay, tmp_path / "three", with_third, cameras=lambda cams: [*cams, cams[1]])
    assert Stream.open(three).num_cameras == 3
    assert run_stream(three, tmp_path / "run", "fls", progress=False).failure == ""
    ate, _ = run_ate(tmp_path / "run")
    assert ate.translation_rmse_m < 1.5e-3, ate.translation_rmse_m


def test_the_gtsam_peer_uses_right_only_observations(clean_replay, tmp_path):
    pytest.importorskip("gtsam")
    from slamlens.io.run_output import read_run_output
    from slamlens.peers import run_peer

    right_only = rewritten(clean_replay, tmp_path / "right_only", odd_right_only)
    result = run_peer("gtsam-inc-fls", right_only, tmp_path / "peer")
    assert result.ok, result.message
    run = read_run_output(tmp_path / "peer")
    gt = run.groundtruth
    k = np.searchsorted(gt.t_ns, run.states.t_ns)
    assert np.max(np.linalg.norm(gt.p[k] - run.states.p, axis=1)) < 5e-3
