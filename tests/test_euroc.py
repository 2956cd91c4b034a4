"""EuRoC ASL reader on the shared V1_01_easy_head folder, and its errors on malformed copies."""

import shutil

import numpy as np
import pytest

from slamlens.datasets.euroc import read_euroc
from slamlens.io.errors import InputFileError


def test_shared_head_folder_facts(v101_head, data_dir):
    seq = read_euroc(v101_head, groundtruth=data_dir / "euroc" / "groundtruth" / "V1_01_easy.txt")
    # 95 stereo pairs; cam1 lists 4 more images (after cam0's last, PNGs not shipped), reported as unpaired.
    assert len(seq.images) == 95
    assert [u[0] for u in seq.images.unpaired] == ["cam1"] * 4
    assert all(p.is_file() for p in seq.images.left + seq.images.right)
    assert seq.images.left[0].name == seq.images.right[0].name == "1403715273262142976.png"
    assert len(seq.imu) == 29120 and seq.imu.t_ns[0] == 1403715273262142976
    assert seq.imu.rate_hz() == pytest.approx(200.0, rel=1e-3)
    np.testing.assert_allclose(seq.imu.omega[0], [-0.0020943951023931952, 0.017453292519943295, 0.07749261878854824])
    # The yaml's calibration, as written in cam0/sensor.yaml and imu0/sensor.yaml.
    np.testing.assert_array_equal(seq.cameras[0].intrinsics, [458.654, 457.296, 367.215, 248.375])
    np.testing.assert_array_equal(seq.cameras[1].distortion, [-0.28368365, 0.07451284, -0.00010473, -3.55590700e-05])
    assert seq.cameras[0].T_BC[0, 3] == -0.0216401454975 and seq.cameras[1].T_BC[1, 3] == 0.0453689425024
    assert (seq.cameras[0].width, seq.cameras[0].height, seq.cameras[0].rate_hz) == (752, 480, 20.0)
    assert seq.imu_noise.gyroscope_noise_density == 1.6968e-04 and seq.imu_noise.accelerometer_random_walk == 3e-3
    # TUM ground truth: poses only, starting after the IMU (about 1.04 s after the first image).
    assert seq.groundtruth.v is None
    assert 1.0 < (seq.groundtruth.t_ns[0] - seq.imu.t_ns[0]) * 1e-9 < 1.1
    assert seq.groundtruth.t_ns[-1] <= seq.imu.t_ns[-1]


def test_asl_states_groundtruth_has_velocity_and_biases(v101_head, data_dir):
    seq = read_euroc(v101_head, groundtruth=data_dir / "euroc" / "groundtruth" / "V1_01_easy_20hz_states.csv")
    gt = seq.groundtruth
    assert gt.v is not None and gt.b_g.shape == (len(gt), 3)
    np.testing.assert_allclose(gt.b_g[0], [-0.00224703, 0.0215352, 0.0770299])
    np.testing.assert_allclose(np.linalg.norm(gt.q_wxyz, axis=1), 1.0, atol=1e-12)


@pytest.fixture
def head_copy(v101_head, tmp_path):
    """A writable copy of the small files (PNGs are linked, not copied)."""
    root = tmp_path / "mav0"
    for sub in ("cam0", "cam1", "imu0"):
        (root / sub).mkdir(parents=True)
        for name in ("data.csv", "sensor.yaml"):
            shutil.copy(v101_head / "mav0" / sub / name, root / sub / name)
        if sub != "imu0":
            (root / sub / "data").symlink_to(v101_head / "mav0" / sub / "data")
    return root


def rewrite(path, edit):
    path.write_text(edit(path.read_text()))


@pytest.mark.parametrize(
    "name, edit, message",
    [
        ("imu0/data.csv", lambda s: s.replace(",a_RS_S_z [m s^-2]", "", 1), r"imu0/data.csv:1: header has 6 columns"),
        ("imu0/data.csv", lambda s: s[: s.rindex(",")], r"imu0/data.csv:29121: truncated last line: 6 of 7"),
        ("imu0/data.csv", lambda s: s.replace("1403715273267142912,", "1403715273262142976,", 1),
         r"imu0/data.csv:3: column 't_ns' repeats"),
        ("imu0/data.csv", lambda s: s.replace("-0.0013962634015954637", "nan", 1), r"imu0/data.csv:3: column 'wx' is nan"),
        ("cam0/data.csv", lambda s: s.replace("1403715273312143104,", "1403715273212143104,", 1),
         r"cam0/data.csv:3: column 't_ns' goes backwards"),
        ("cam1/sensor.yaml", lambda s: s.replace("distortion_coefficients", "dist"), r"missing field 'distortion_coefficients'"),
        ("imu0/sensor.yaml", lambda s: s.replace("gyroscope_noise_density", "gnd"), r"missing field 'gyroscope_noise_density'"),
        ("cam0/sensor.yaml", lambda s: s.replace("0.999660727178", "1.5"), r"not a rigid transform"),
    ],
)  # fmt: skip
def test_malformed_euroc_files(head_copy, name, edit, message):
    rewrite(head_copy / name, edit)
    with pytest.raises(InputFileError, match=message):
        read_euroc(head_copy.parent)


def test_missing_png_is_reported_not_paired(head_copy, v101_head):
    rewrite(head_copy / "cam1" / "data.csv", lambda s: s.replace("1403715273312143104.png", "gone.png"))
    seq = read_euroc(head_copy)
    assert len(seq.images) == 94
    assert any("missing file" in reason and t == 1403715273312143104 for _, t, reason in seq.images.unpaired)


def test_groundtruth_file_errors(tmp_path):
    bad = tmp_path / "gt_states.csv"
    bad.write_text("#t,px,py,pz,qw,qx,qy,qz,vx,vy,vz,bgx,bgy,bgz,bax,bay,baz\n"
                   "1,0,0,0,1,0,0,0,0,0,0,0,0,0,0,0,0\n1,0,0,0,1,0,0,0,0,0,0,0,0,0,0,0,0\n")  # fmt: skip
    from slamlens.io.states import read_groundtruth

    with pytest.raises(InputFileError, match=r"gt_states.csv:3: column 't_ns' repeats"):
        read_groundtruth(bad)
    bad.write_text("#t,px,py,pz,qw,qx,qy,qz,vx,vy,vz,bgx,bgy,bgz,bax,bay,baz\n"
                   "1,0,0,0,2,0,0,0,0,0,0,0,0,0,0,0,0\n")  # fmt: skip
    with pytest.raises(InputFileError, match=r"gt_states.csv:2: quaternion norm is 2"):
        read_groundtruth(bad)


def test_groundtruth_inside_the_folder_is_used(head_copy, data_dir):
    states = head_copy / "state_groundtruth_estimate0"
    states.mkdir()
    shutil.copy(data_dir / "euroc" / "groundtruth" / "V1_01_easy_20hz_states.csv", states / "data.csv")
    seq = read_euroc(head_copy)
    assert seq.groundtruth_path == states / "data.csv" and len(seq.groundtruth) == 2895 and seq.groundtruth.v is not None


def test_euroc_to_stream_round_trip(v101_head, data_dir, tmp_path):
    """What the front end does: EuRoC calibration, IMU and ground truth into a stream, read back unchanged."""
    from slamlens.io.stream import Stream, StreamWriter

    seq = read_euroc(v101_head, groundtruth=data_dir / "euroc" / "groundtruth" / "V1_01_easy.txt")
    with StreamWriter(tmp_path, seq.stream_calibration(pixel_sigma=0.8), source="EuRoC V1_01_easy_head") as w:
        w.add_imu(seq.imu.t_ns, seq.imu.omega, seq.imu.accel)
        for t in seq.images.t_ns[:3]:
            w.add_frame(t, [], np.empty((0, 2)))
        w.set_groundtruth(seq.groundtruth)
    stream = Stream.open(tmp_path)
    np.testing.assert_array_equal(stream.imu.t_ns, seq.imu.t_ns)
    np.testing.assert_allclose(stream.imu.accel, seq.imu.accel, rtol=1e-9)  # 10 significant digits
    for ours, theirs in zip(stream.calibration.cameras, seq.cameras, strict=True):
        np.testing.assert_array_equal(ours.T_BC, theirs.T_BC)
        np.testing.assert_array_equal(ours.distortion, theirs.distortion)
    assert stream.calibration.imu == seq.imu_noise and stream.calibration.pixel_sigma == 0.8
    assert stream.groundtruth_states is None and len(stream.groundtruth) == len(seq.groundtruth)
    assert stream.t0_ns == seq.imu.t_ns[0] and [f.t_ns for f in stream] == seq.images.t_ns[:3].tolist()
