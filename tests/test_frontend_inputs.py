"""Bad and awkward inputs to the front end, on small EuRoC folders built in tmp_path from four real stereo
pairs of the shared V1_01 images: corrupt, missing, wrongly sized and blank images, left/right timestamps that
do not match, textureless frames, and the cache and command line around them."""

import shutil

import cv2
import numpy as np
import pytest

from slamlens.cli.main import main
from slamlens.frontend.cache import ensure_frontend_stream
from slamlens.frontend.run import run_frontend
from slamlens.frontend.settings import FrontendSettings
from slamlens.io.stream import Stream

PAIRS = 4


@pytest.fixture
def euroc(tmp_path, v101_head):
    """A EuRoC folder with the first PAIRS real stereo pairs and the IMU samples up to just after them."""
    src = v101_head / "mav0"
    if not src.is_dir():
        pytest.skip("V1_01_easy_head not in the shared data")
    root = tmp_path / "seq" / "mav0"
    times = [line.split(",")[0] for line in (src / "cam0" / "data.csv").read_text().splitlines()[1:PAIRS + 1]]
    for cam in ("cam0", "cam1"):
        (root / cam / "data").mkdir(parents=True)
        shutil.copy(src / cam / "sensor.yaml", root / cam / "sensor.yaml")
        for t in times:
            shutil.copy(src / cam / "data" / f"{t}.png", root / cam / "data" / f"{t}.png")
        write_list(root / cam, times)
    (root / "imu0").mkdir()
    shutil.copy(src / "imu0" / "sensor.yaml", root / "imu0" / "sensor.yaml")
    imu_lines = (src / "imu0" / "data.csv").read_text().splitlines()[: 10 * PAIRS + 5]
    (root / "imu0" / "data.csv").write_text("\n".join(imu_lines) + "\n")
    return root, times


def write_list(camera_dir, times):
    lines = ["#timestamp [ns],filename"] + [f"{t},{t}.png" for t in times]
    (camera_dir / "data.csv").write_text("\n".join(lines) + "\n")


def image(root, cam, t):
    return root / cam / "data" / f"{t}.png"


def run(root, tmp_path, tracker="brisk", **kw):
    messages = []
    result = run_frontend(root.parent, tmp_path / f"out_{tracker}", tracker=tracker, log=messages.append, **kw)
    return result, messages


@pytest.mark.parametrize("tracker", ["brisk", "klt"])
def test_clean_folder_uses_every_pair(euroc, tmp_path, tracker):
    root, times = euroc
    result, messages = run(root, tmp_path, tracker)
    assert messages == [] and len(result.stats) == PAIRS
    assert [s.t_ns for s in result.stats] == [int(t) for t in times]


def test_corrupt_png_is_skipped_with_its_path(euroc, tmp_path):
    root, times = euroc
    image(root, "cam0", times[1]).write_bytes(b"\x89PNG\r\n\x1a\n this is not really a png")
    result, messages = run(root, tmp_path)
    assert len(result.stats) == PAIRS - 1
    assert len(messages) == 1 and f"{times[1]}.png: cannot decode image" in messages[0]
    assert result.skipped[0][0] == int(times[1])
    assert Stream.open(result.stream_path).meta["skipped"][0]["t_ns"] == int(times[1])


def test_missing_png_and_mismatched_timestamps_are_reported(euroc, tmp_path):
    root, times = euroc
    image(root, "cam1", times[0]).unlink()  # listed in cam1/data.csv, file gone
    shifted = list(times)
    shifted[2] = str(int(times[2]) + 1_000_000)  # right image 1 ms late: no partner for either
    image(root, "cam1", times[2]).rename(image(root, "cam1", shifted[2]))
    write_list(root / "cam1", shifted)
    result, messages = run(root, tmp_path)
    assert [s.t_ns for s in result.stats] == [int(times[1]), int(times[3])]
    text = "\n".join(messages)
    assert f"missing file {image(root, 'cam1', times[0])}" in text
    assert f"cam0 image t={times[2]}: cam0: no cam1 image at this time" in text
    assert f"cam1 image t={shifted[2]}: cam1: no cam0 image at this time" in text


@pytest.mark.parametrize("tracker", ["brisk", "klt"])
def test_black_and_textureless_frames_are_skipped(euroc, tmp_path, tracker):
    root, times = euroc
    black = np.zeros((480, 752), np.uint8)
    cv2.imwrite(str(image(root, "cam0", times[1])), black)
    cv2.imwrite(str(image(root, "cam1", times[1])), black)
    # A smooth gradient: plenty of gray-level spread (std ~ 60) but no corner to detect or track.
    ramp = np.tile(np.linspace(20, 230, 752), (480, 1))
    ramp = cv2.GaussianBlur(ramp, (0, 0), 5).astype(np.uint8)
    cv2.imwrite(str(image(root, "cam0", times[2])), ramp)
    cv2.imwrite(str(image(root, "cam1", times[2])), ramp)
    result, messages = run(root, tmp_path, tracker)
    assert [s.t_ns for s in result.stats] == [int(times[0]), int(times[3])]
    assert "no texture (gray-level std 0.00" in messages[0]
    assert f"frame at t={times[2]} ns: no texture to track" in messages[1]
    # Tracking resumes across the gap: the last frame still sees landmarks of the first.
    assert result.stats[1].tracked > 0


def test_wrong_image_size_is_skipped(euroc, tmp_path):
    root, times = euroc
    small = cv2.imread(str(image(root, "cam1", times[3])), cv2.IMREAD_GRAYSCALE)[:240, :376]
    cv2.imwrite(str(image(root, "cam1", times[3])), small)
    result, messages = run(root, tmp_path)
    assert len(result.stats) == PAIRS - 1
    assert "image is 376x240, calibration says 752x480" in messages[0]


def test_no_usable_frame_is_an_error(euroc, tmp_path):
    root, times = euroc
    for t in times:
        cv2.imwrite(str(image(root, "cam0", t)), np.zeros((480, 752), np.uint8))
    with pytest.raises(ValueError, match="no usable stereo frame among 4"):
        run(root, tmp_path)
    assert not (tmp_path / "out_brisk" / "stream.yaml").exists()  # no half-written stream


def test_cache_is_reused_only_for_identical_input_and_settings(euroc, tmp_path):
    root, _ = euroc
    cache = tmp_path / "cache"
    messages = []

    def ensure(folder, settings=None):
        messages.clear()
        path = ensure_frontend_stream(folder, cache, "klt", settings, max_frames=2, log=messages.append)
        return path, any("reusing cached stream" in m for m in messages)

    first, reused = ensure(root.parent)
    assert not reused and Stream.open(first).num_frames == 2 and "running klt" in messages[0]
    again, reused = ensure(root)  # mav0 or its parent: the same input
    assert reused and again == first
    other, reused = ensure(root.parent, FrontendSettings(klt_target_features=100))
    assert not reused and other != first
    (first / "stream.yaml").unlink()  # an interrupted run: not a valid cache
    _, reused = ensure(root.parent)
    assert not reused and (first / "stream.yaml").is_file()
    (root / "cam0" / "data.csv").write_text((root / "cam0" / "data.csv").read_text() + "\n")  # input changed
    changed, reused = ensure(root.parent)
    assert not reused and changed != first


def test_cli_writes_stream_and_prints_stats(euroc, tmp_path, capsys):
    root, _ = euroc
    out = tmp_path / "cli_out"
    assert main(["frontend", str(root.parent), "--out", str(out), "--tracker", "klt", "--stats",
                 "--no-progress"]) == 0  # fmt: skip
    text = capsys.readouterr().out
    assert "stereo" in text and "epi_in" in text and "survival_mean" in text and "ms_per_frame" in text
    assert f"wrote {out} ({PAIRS} frames, 0 skipped" in text
    assert Stream.open(out).num_frames == PAIRS


def test_cli_reports_a_folder_that_is_not_euroc(tmp_path, capsys):
    assert main(["frontend", str(tmp_path), "--out", str(tmp_path / "o")]) == 1
    assert "not an EuRoC ASL folder" in capsys.readouterr().err


def test_predicted_pose_drives_the_motion_check(euroc, tmp_path):
    root, _ = euroc
    from slamlens.io.calibration import read_euroc_camera_yaml

    T_BC0 = read_euroc_camera_yaml(root / "cam0" / "sensor.yaml").T_BC
    # The vehicle is static: the body pose that puts the left camera at the world origin, every frame.
    still = np.linalg.inv(T_BC0)
    result, _ = run(root, tmp_path, predict=lambda t_ns: still)
    assert all(s.motion_check == "predicted" for s in result.stats)
    assert all(np.allclose(T, np.eye(4), atol=1e-12) for T in result.poses)
    assert min(s.tracked for s in result.stats[1:]) > 250  # as many as with PnP RANSAC (measured ~300-450)
    # A prediction jumping 30 cm makes every landmark reproject far from its match: all rejected, re-created
    # (triangulated from the predicted pose); with the prediction then steady, tracking resumes.
    moved = still.copy()
    moved[:3, 3] += [0.3, 0.0, 0.0]
    calls = iter([still] + [moved] * (PAIRS - 1))
    result, _ = run(root, tmp_path / "moved", predict=lambda t_ns: next(calls))
    jump = result.stats[1]
    assert jump.tracked == 0 and jump.rejected > 250 and jump.new_landmarks >= jump.rejected
    assert min(s.tracked for s in result.stats[2:]) > 250


def test_cli_settings_overrides_and_groundtruth(euroc, tmp_path, data_dir, capsys):
    root, _ = euroc
    out = tmp_path / "o"
    gt = data_dir / "euroc" / "groundtruth" / "V1_01_easy.txt"
    assert main(["frontend", str(root.parent), "--out", str(out), "--tracker", "klt", "--no-progress",
                 "--set", "klt_target_features=50", "--set", "max_epipolar_px=1.5", "--groundtruth", str(gt)]) == 0
    stream = Stream.open(out)
    assert stream.meta["settings"]["klt_target_features"] == 50 and stream.meta["settings"]["max_epipolar_px"] == 1.5
    assert stream.groundtruth is not None and len(stream.groundtruth.t) > 1000
    assert max(len(f) for f in stream) <= 50
    assert main(["frontend", str(root.parent), "--out", str(out), "--set", "klt_target_features=many"]) == 1
    # The same wording as every --set (slamlens.settings_overrides): the item, then what was expected.
    err = capsys.readouterr().err
    assert "--set klt_target_features=many:" in err and "integer" in err, err
    assert main(["frontend", str(root.parent), "--out", str(out), "--set", "nonsense=1"]) == 1
    err = capsys.readouterr().err
    assert "unknown setting 'nonsense'" in err and "max_epipolar_px" in err, err
