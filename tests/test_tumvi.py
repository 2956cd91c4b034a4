"""TUM-VI end to end: a TUM-VI-style folder (the V1_01 head images re-rendered through TUM-VI's equidistant
fisheye lenses, Kalibr calibration in dso/, mocap0 poses) read, run through the front end and an estimator; and
``simulate euroc-replay --camera tumvi`` flown by an estimator."""

import json

import numpy as np
import pytest

from slamlens.cli.main import main
from slamlens.datasets.euroc import read_euroc
from slamlens.frontend.run import run_frontend
from slamlens.frontend.stereo_geometry import triangulate_matches
from slamlens.io.calibration import stereo_rig
from slamlens.io.states import read_groundtruth
from slamlens.io.stream import Stream
from slamlens.sim.tumvi_calibration import tumvi_cameras
from tumvi_folder import make_tumvi_folder

FRAMES = 30  # 1.5 s: the ground truth starts about 1 s after the head's first image


@pytest.fixture(scope="module")
def sources(v101_head, data_dir):
    if not (v101_head / "mav0").is_dir():
        pytest.skip("V1_01_easy_head not in the shared data")
    gt = read_groundtruth(data_dir / "euroc" / "groundtruth" / "V1_01_easy.txt")
    return v101_head / "mav0", gt.select(gt.t_ns < gt.t_ns[0] + 10 * 10**9)


@pytest.fixture(scope="module")
def tumvi(sources, tmp_path_factory):
    mav0, gt = sources
    return make_tumvi_folder(tmp_path_factory.mktemp("tumvi") / "dataset-v101_512_16", mav0, FRAMES, groundtruth=gt)


def _median_depth(stream_dir):
    stream = Stream.open(stream_dir)
    rig = stereo_rig(*stream.calibration.cameras)
    frame = next(iter(stream))
    m = frame.seen.all(axis=1)
    points, ok = triangulate_matches(rig, frame.uv[m, 0], frame.uv[m, 1], min_depth=0.0, max_depth=1e6)
    return float(np.median(points[ok, 2]))


def test_folder_calibration_and_ground_truth_come_from_tumvi_files(tumvi, sources):
    _, gt = sources
    seq = read_euroc(tumvi)
    assert [c.distortion_model for c in seq.cameras] == ["equidistant", "equidistant"]
    assert np.array_equal(seq.cameras[1].intrinsics, tumvi_cameras()[1].intrinsics)
    assert (seq.cameras[0].width, seq.cameras[0].height) == (512, 512)
    assert seq.imu_noise.accelerometer_noise_density == 2.0e-3 and seq.imu_noise.rate_hz == 200.0
    assert seq.groundtruth_path.parts[-2:] == ("mocap0", "data.csv")
    assert np.array_equal(seq.groundtruth.t_ns, gt.t_ns) and np.allclose(seq.groundtruth.p, gt.p, atol=1e-9)
    assert len(seq.images) == FRAMES


def test_fisheye_stereo_depths_match_the_pinhole_images(tumvi, sources, tmp_path):
    """The front end undistorts through the equidistant model: the stereo depths of the re-rendered images agree
    with those of the original pinhole images (measured: 1.84 m vs 1.93 m median); read as undistorted
    ('none', which the camchain below claims) the same pixels triangulate 19 % farther."""
    mav0, _ = sources
    pinhole = _median_depth(run_frontend(mav0.parent, tmp_path / "pinhole", max_frames=1).stream_path)
    fisheye = _median_depth(run_frontend(tumvi, tmp_path / "fisheye", max_frames=1).stream_path)
    wrong_root = make_tumvi_folder(tmp_path / "wrong", mav0, 1, distortion_model="none")
    wrong = _median_depth(run_frontend(wrong_root, tmp_path / "wrong_stream", max_frames=1).stream_path)
    assert abs(fisheye / pinhole - 1) < 0.10
    assert abs(wrong / pinhole - 1) > 0.12


def test_tumvi_folder_runs_end_to_end(tumvi, tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", str(tumvi), "--estimator", "msckf", "--out", str(out), "--no-progress"]) == 0
    assert json.loads((out / "run.json").read_text())["status"] == "ok"
    p = np.loadtxt(out / "trajectory.txt")[:, 1:4]
    assert len(p) == FRAMES
    # The vehicle sits on the floor for these frames: the estimate stays within a few cm of where it started,
    # and of the mocap0 poses over the last 0.5 s (where they overlap).
    assert np.linalg.norm(p - p[0], axis=1).max() < 0.05
    capsys.readouterr()
    mocap = tumvi / "mav0" / "mocap0" / "data.csv"
    assert main(["evaluate", "ate", "--ref", str(mocap), "--est", str(out), "--json"]) == 0
    ate = json.loads(capsys.readouterr().out)
    assert ate["pairs"] >= 8 and ate["translation_rmse_m"] < 0.05


def test_tumvi_replay_is_flown_through_the_fisheye_model(tmp_path, capsys):
    stream, run = tmp_path / "stream", tmp_path / "run"
    assert main(["simulate", "euroc-replay", "--builtin", "--camera", "tumvi", "--duration", "8", "--out",
                 str(stream), "--quiet"]) == 0  # fmt: skip
    cameras = Stream.open(stream).calibration.cameras
    assert [(c.distortion_model, c.width, c.height) for c in cameras] == [("equidistant", 512, 512)] * 2
    assert main(["run", str(stream), "--estimator", "msckf", "--out", str(run), "--no-progress"]) == 0
    capsys.readouterr()
    assert main(["evaluate", "ate", "--est", str(run), "--json"]) == 0
    ate = json.loads(capsys.readouterr().out)
    # Measured 1.6 cm / 0.7 deg on 10 s (EuRoC's rig: 1.1 cm / 0.4 deg).
    assert ate["translation_rmse_m"] < 0.05 and ate["rotation_rmse_deg"] < 2.0
