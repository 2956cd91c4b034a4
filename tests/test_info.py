"""``slamlens info`` on a stream directory and on the shared EuRoC folder."""

import json

import pytest

from slamlens.cli.main import main
from test_stream import write_example


def run_json(capsys, *argv):
    assert main(["info", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_info_on_stream(tmp_path, capsys):
    write_example(tmp_path, frames=12, per_frame=7)
    s = run_json(capsys, str(tmp_path))
    assert (s["kind"], s["frames"], s["imu_samples"], s["observations"]) == ("stream", 12, 125, 84)
    assert s["frame_rate_hz"] == 20.0 and s["imu_rate_hz"] == 200.0
    # Frame k sees landmarks k..k+6: 18 landmarks, lengths 1..7 (ends) and 7 (middle): mean 84/18.
    assert s["landmarks"] == 18 and s["track_length"]["mean"] == pytest.approx(84 / 18, abs=1e-3)
    assert s["landmarks_per_frame"] == {"mean": 7.0, "median": 7.0, "min": 7.0, "max": 7.0}
    assert s["groundtruth"]["frames_covered"] == 1.0 and s["groundtruth_states"] and s["initial_state"]
    assert s["calibration"]["pixel_sigma"] == 0.5 and len(s["calibration"]["cameras"]) == 2
    assert s["imu_span"]["start_s"] == 0.0 and s["frames_span"]["start_s"] == pytest.approx(0.002)
    assert main(["info", str(tmp_path)]) == 0
    assert "frames: 12" in capsys.readouterr().out


def test_info_on_euroc_folder(v101_head, data_dir, capsys):
    gt = data_dir / "euroc" / "groundtruth" / "V1_01_easy.txt"
    s = run_json(capsys, str(v101_head), "--groundtruth", str(gt))
    assert (s["kind"], s["stereo_frames"], s["imu_samples"], len(s["unpaired_images"])) == ("euroc", 95, 29120, 4)
    assert s["duration_s"] == pytest.approx(145.6, abs=0.01) and s["frame_rate_hz"] == 20.0
    # Ground truth starts 1.04 s after the first image: 74 of the 95 frames (4.7 s) lie inside it.
    assert s["groundtruth"]["start_s"] == pytest.approx(1.04, abs=0.001)
    assert s["groundtruth"]["frames_covered"] == pytest.approx(74 / 95)


def test_info_rejects_other_folders(tmp_path, capsys):
    assert main(["info", str(tmp_path)]) == 1
    assert "neither a slamlens stream" in capsys.readouterr().err
