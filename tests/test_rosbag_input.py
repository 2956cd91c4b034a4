"""ROS 1 and ROS 2 bags written from the shared V1_01 head folder (rosbags' writer, in tmp) yield the same
front-end stream as the ASL folder itself, file for file; and a bag's bad topics, missing calibration and
unsynchronized stereo are refused with messages that name them."""

import numpy as np
import pytest

from bag_writer import write_bag
from slamlens.cli.main import main
from slamlens.datasets.inputs import SequenceInput
from slamlens.frontend.run import run_frontend
from slamlens.io.errors import InputFileError
from slamlens.io.states import NavStates, read_groundtruth
from slamlens.io.stream import Stream

FRAMES = 12  # the front end on 12 of the 95 pairs: every part of the reader, a few seconds per input
STREAM_FILES = ("frames.csv", "observations.csv", "imu.csv", "calibration.yaml")


@pytest.fixture(scope="module")
def head(v101_head, data_dir):
    mav0 = v101_head / "mav0"
    if not mav0.is_dir():
        pytest.skip("V1_01_easy_head not in the shared data")
    gt_file = data_dir / "euroc" / "groundtruth" / "V1_01_easy.txt"
    return mav0, gt_file


@pytest.fixture(scope="module")
def bags(head, tmp_path_factory):
    mav0, gt_file = head
    folder = tmp_path_factory.mktemp("bags")
    times = [int(line.split(",")[0]) for line in (mav0 / "cam0" / "data.csv").read_text().splitlines()[1:]]
    imu_until = times[FRAMES] + 1_000_000_000
    gt = read_groundtruth(gt_file)
    gt = gt.select(gt.t_ns <= imu_until)
    return {"ros1": write_bag(folder / "v101.bag", mav0, frames=FRAMES + 2, imu_until_ns=imu_until, groundtruth=gt),
            "ros2": write_bag(folder / "v101_ros2", mav0, ros2=True, frames=FRAMES + 2, imu_until_ns=imu_until,
                              groundtruth=gt),
            "gt": gt, "folder": folder}  # fmt: skip


@pytest.fixture(scope="module")
def folder_stream(head, tmp_path_factory):
    mav0, _ = head
    out = tmp_path_factory.mktemp("folder") / "stream"
    run_frontend(mav0.parent, out, max_frames=FRAMES)
    return out


@pytest.mark.parametrize("kind", ["ros1", "ros2"])
def test_bag_gives_the_folders_stream_file_for_file(kind, head, bags, folder_stream, tmp_path):
    mav0, _ = head
    out = tmp_path / "stream"
    result = run_frontend(SequenceInput.of(bags[kind], calibration=mav0.parent), out, max_frames=FRAMES)
    assert len(result.stats) == FRAMES
    for name in STREAM_FILES:
        assert (out / name).read_bytes() == (folder_stream / name).read_bytes(), name
    # The ground truth came from the bag's Vicon topic: the poses written into it, at their stamps.
    gt, written = Stream.open(out).groundtruth, bags["gt"]
    assert gt is not None and len(gt.t) == len(written)
    assert np.allclose(gt.t, (written.t_ns - Stream.open(out).t0_ns) * 1e-9, atol=1e-6)
    assert np.allclose(gt.p, written.p, atol=1e-9) and np.allclose(gt.q_wxyz, written.q_wxyz, atol=1e-9)


def test_bag_topics_and_types_are_named_when_wrong(head, bags):
    mav0, _ = head
    with pytest.raises(InputFileError, match=r"cam0 topic '/left' is not in the bag; its topics: /cam0/image_raw "
                                             r"\(sensor_msgs/msg/Image, 14\)"):
        SequenceInput.of(bags["ros1"], calibration=mav0, topics={"cam0": "/left"}).read()
    with pytest.raises(InputFileError, match="IMU topic '/cam1/image_raw' carries sensor_msgs/msg/Image, expected "
                                             "sensor_msgs/msg/Imu"):
        SequenceInput.of(bags["ros2"], calibration=mav0, topics={"imu": "/cam1/image_raw"}).read()


def test_bag_without_calibration_is_refused(bags, tmp_path):
    with pytest.raises(InputFileError, match="a ROS bag carries no calibration: give --calibration"):
        SequenceInput.of(bags["ros1"]).read()
    camchain = tmp_path / "camchain.yaml"
    camchain.write_text("cam0: {camera_model: pinhole, intrinsics: [1, 1, 1, 1], distortion_model: equidistant, "
                        "distortion_coeffs: [0, 0, 0, 0], resolution: [752, 480], T_cam_imu: "
                        "[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}\n")
    with pytest.raises(InputFileError, match="holds no IMU noise: give --imu-calibration"):
        SequenceInput.of(bags["ros1"], calibration=camchain).read()


def test_unsynchronized_stereo_is_named(head, tmp_path):
    mav0, _ = head
    first = int((mav0 / "cam0" / "data.csv").read_text().splitlines()[1].split(",")[0])
    bag = write_bag(tmp_path / "offset.bag", mav0, frames=3, imu_until_ns=first, cam1_offset_ns=5_000_000)
    with pytest.raises(InputFileError, match=r"no image at the same header stamp \(median offset 5.000 ms\): the "
                                             "stereo pair is not synchronized"):
        SequenceInput.of(bag, calibration=mav0).read()


def test_info_summarizes_a_bag(head, bags, capsys):
    mav0, _ = head
    assert main(["info", str(bags["ros1"]), "--calibration", str(mav0), "--json"]) == 0
    import json

    summary = json.loads(capsys.readouterr().out)
    assert summary["kind"] == "rosbag" and summary["stereo_frames"] == FRAMES + 2
    assert summary["topics"]["/imu0"]["type"] == "sensor_msgs/msg/Imu"
    assert summary["topics_used"]["groundtruth"] == "/vicon/firefly_sbx/firefly_sbx"
    assert summary["groundtruth"]["samples"] == len(bags["gt"])
    assert summary["calibration"]["cameras"][0]["distortion_model"] == "radial-tangential"
    assert main(["info", str(bags["ros2"])]) == 0  # without calibration: the topics, and what is missing
    text = capsys.readouterr().out
    assert "/cam1/image_raw:" in text and "messages: 14" in text and "give --calibration" in text


def test_leica_positions_give_the_ate_and_say_why_there_is_no_nees(head, bags, tmp_path, capsys):
    """A bag whose ground truth is EuRoC's /leica/position (PointStamped): found without --topics, carried into
    the stream and the run folder as positions only; the ATE of the positions equals the one against the full
    poses (alignment uses positions only), the rotation error and NEES are skipped with the reason."""
    import json

    from slamlens.eval.report_html import summarize_run

    mav0, gt_file = head
    # V1_01's ground truth starts about 1 s after its images: 32 frames give 11 with ground truth.
    frames = 32
    times = [int(line.split(",")[0]) for line in (mav0 / "cam0" / "data.csv").read_text().splitlines()[1:]]
    gt = read_groundtruth(gt_file)
    gt = gt.select(gt.t_ns <= times[frames] + 1_000_000_000)
    bag = write_bag(tmp_path / "leica.bag", mav0, frames=frames, imu_until_ns=int(gt.t_ns[-1]),
                    groundtruth=NavStates(t_ns=gt.t_ns, p=gt.p, q_wxyz=None))  # fmt: skip
    run = tmp_path / "run"
    assert main(["run", str(bag), "--calibration", str(mav0.parent), "--estimator", "msckf", "--out", str(run),
                 "--no-progress", "--cache", str(tmp_path / "cache")]) == 0  # fmt: skip
    assert json.loads((run / "run.json").read_text())["groundtruth"] == "groundtruth_positions.csv"
    capsys.readouterr()
    assert main(["evaluate", "ate", "--est", str(run), "--json"]) == 0
    own = json.loads(capsys.readouterr().out)
    assert own["rotation_rmse_deg"] is None and "positions only" in own["rotation_skipped"]
    assert main(["evaluate", "ate", "--est", str(run), "--ref", str(gt_file), "--json"]) == 0
    full = json.loads(capsys.readouterr().out)
    assert full["rotation_rmse_deg"] is not None and full["translation_rmse_m"] > 0
    with_truth = int(np.sum(np.asarray(times[:frames]) >= gt.t_ns[0]))
    assert own["pairs"] == full["pairs"] == with_truth > 5
    assert own["translation_rmse_m"] == pytest.approx(full["translation_rmse_m"], rel=1e-6)
    assert main(["evaluate", "ate", "--est", str(run)]) == 0
    assert "no rotation error: the reference holds positions only" in capsys.readouterr().out
    summary = summarize_run(run)
    assert summary.ate is not None and summary.nees is None
    assert any(n.startswith("no NEES: ") and "NEES needs the true orientation" in n for n in summary.notes)
    assert main(["evaluate", "nees", str(run)]) != 0
    assert "NEES needs the true orientation" in capsys.readouterr().err
    assert main(["info", str(bag), "--calibration", str(mav0.parent), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["topics_used"]["groundtruth"] == "/leica/position"
