"""The measurement stream: write/read round trip, frame-by-frame iteration, and malformed-file errors."""

import numpy as np
import pytest
import yaml

from slamlens.io.calibration import CameraCalibration
from slamlens.io.errors import InputFileError
from slamlens.io.initial_state import InitialState
from slamlens.io.states import NavStates
from slamlens.io.stream import Stream, StreamWriter
from slamlens.io.stream_calibration import StreamCalibration
from slamlens.models import ImuNoise

T0 = 1_403_715_273_262_142_976  # a EuRoC-like epoch: beyond float64's integer range, so ns must stay int64


def calibration(stereo=True):
    cam = CameraCalibration(np.array([458.0, 457.0, 367.0, 248.0]), "radial-tangential",
                            np.array([-0.28, 0.07, 2e-4, 2e-5]), 752, 480, np.eye(4), 20.0)  # fmt: skip
    cams = [cam, CameraCalibration(cam.intrinsics, "none", np.zeros(4), 752, 480, np.eye(4), 20.0)]
    imu = ImuNoise(1.7e-4, 1.9e-5, 2e-3, 3e-3, 200.0)
    return StreamCalibration(cameras=cams if stereo else cams[:1], imu=imu, pixel_sigma=0.5)


def write_example(path, frames=12, per_frame=7, block=None):
    """A small stream: 200 Hz IMU, 20 Hz frames; frame k sees landmarks k..k+per_frame-1, odd ids mono."""
    rng = np.random.default_rng(3)
    imu_t = T0 + np.arange(0, frames * 10 + 5) * 5_000_000
    truth = NavStates(imu_t[::10], rng.normal(size=(len(imu_t[::10]), 3)), np.tile([1.0, 0, 0, 0], (len(imu_t[::10]), 1)),
                      rng.normal(size=(len(imu_t[::10]), 3)), np.zeros((len(imu_t[::10]), 3)), np.ones((len(imu_t[::10]), 3)))  # fmt: skip
    written = []
    with StreamWriter(path, calibration(), source="unit test", meta={"seed": 3}) as w:
        w.add_imu(imu_t, rng.normal(size=(imu_t.size, 3)), rng.normal(size=(imu_t.size, 3)))
        for k in range(frames):
            ids = np.arange(k, k + per_frame)
            left = rng.uniform(0, 700, size=(per_frame, 2))
            right = rng.uniform(0, 700, size=(per_frame, 2))
            right[ids % 2 == 1] = np.nan
            t = T0 + 2_000_000 + k * 50_000_000
            w.add_frame(t, ids, left, right)
            written.append((t, ids, left, right))
        w.set_groundtruth(truth)
        w.set_initial_state(InitialState(int(T0), np.zeros(3), np.array([1.0, 0, 0, 0]), np.ones(3), np.zeros(3),
                                         np.zeros(3), np.full(15, 0.05)))  # fmt: skip
        w.set_landmarks(np.arange(frames + per_frame), rng.normal(size=(frames + per_frame, 3)))
    return written, truth


def test_round_trip_frame_by_frame(tmp_path):
    written, truth = write_example(tmp_path)
    stream = Stream.open(tmp_path)
    assert stream.t0_ns == T0 and len(stream) == 12 and stream.source == "unit test" and stream.meta == {"seed": 3}
    assert stream.calibration.stereo and stream.calibration.pixel_sigma == 0.5
    np.testing.assert_array_equal(stream.calibration.cameras[0].distortion, [-0.28, 0.07, 2e-4, 2e-5])
    imu_seen = 0
    # Small blocks force frames to straddle block boundaries.
    for frame, (t, ids, left, right) in zip(stream.frames(block_rows=5), written, strict=True):
        assert frame.t_ns == t and frame.t == pytest.approx((t - T0) * 1e-9, abs=1e-12)
        np.testing.assert_array_equal(frame.landmark_ids, ids)
        np.testing.assert_allclose(frame.uv[:, 0], left, atol=5e-7)  # written with 6 decimals
        np.testing.assert_allclose(frame.uv[:, 1], right, atol=5e-7)
        np.testing.assert_array_equal(frame.seen[:, 1], ids % 2 == 0)
        assert frame.num_pixels == ids.size + int(np.sum(ids % 2 == 0))
        assert np.all(frame.imu.t_ns <= t) and (frame.index == 0 or frame.imu.t_ns[0] > written[frame.index - 1][0])
        imu_seen += len(frame.imu)
    assert imu_seen == np.searchsorted(stream.imu.t_ns, written[-1][0], side="right")
    states = stream.groundtruth_states
    np.testing.assert_array_equal(states.t_ns, truth.t_ns)
    np.testing.assert_allclose(states.v, truth.v, atol=1e-9)
    gt = stream.groundtruth
    np.testing.assert_allclose(gt.t, (truth.t_ns - T0) * 1e-9, atol=1e-6)  # TUM keeps microseconds here
    assert stream.initial_state.sigma[3] == 0.05
    assert stream.landmarks[1].shape == (19, 3)


def test_mono_stream_has_nan_right_pixels(tmp_path):
    with StreamWriter(tmp_path, calibration(stereo=False)) as w:
        w.add_imu([T0], [[0, 0, 0]], [[0, 0, 9.81]])
        w.add_frame(T0 + 1, [4, 5], [[1, 2], [3, 4]])
        w.add_frame(T0 + 2, [], np.empty((0, 2)), None)  # a mono simulator's "no right camera"
    frames = list(Stream.open(tmp_path))
    assert not Stream.open(tmp_path).calibration.stereo
    assert frames[0].uv.shape == (2, 1, 2) and len(frames[1]) == 0


def test_writer_rejects_bad_input_and_leaves_no_stream(tmp_path):
    with pytest.raises(ValueError, match="does not increase"):
        with StreamWriter(tmp_path, calibration()) as w:
            w.add_frame(T0 + 5, [1], [[1, 1]])
            w.add_frame(T0 + 5, [1], [[1, 1]])
    assert not (tmp_path / "stream.yaml").exists() and not (tmp_path / "observations.csv").exists()
    with pytest.raises(InputFileError, match="no stream.yaml"):
        Stream.open(tmp_path)
    w = StreamWriter(tmp_path / "b", calibration())
    with pytest.raises(ValueError, match="repeats"):
        w.add_frame(T0, [1, 1], [[1, 1], [2, 2]])
    with pytest.raises(ValueError, match="increase strictly"):
        w.add_imu([T0 + 2, T0 + 1], np.zeros((2, 3)), np.zeros((2, 3)))


def corrupt(path, name, edit):
    target = path / name
    target.write_text(edit(target.read_text()))


def replace_line(n, text):
    def edit(content):
        lines = content.splitlines(keepends=True)
        lines[n - 1] = text
        return "".join(lines)

    return edit


@pytest.mark.parametrize(
    "name, edit, message",
    [
        ("imu.csv", lambda s: s.replace("#t_ns,wx,wy,wz,ax,ay,az", "#t_ns,wx,wy,wz,ax,ay"), r"imu.csv:1: .*missing az"),
        ("imu.csv", replace_line(4, "1403715273262142976,1,2,3,4,5,6\n"), r"imu.csv:4: column 't_ns' goes backwards"),
        ("imu.csv", lambda s: s.replace(s.splitlines()[2], s.splitlines()[1]), r"imu.csv:3: column 't_ns' repeats"),
        ("imu.csv", replace_line(5, "1403715273282142976,1,nan,3,4,5,6\n"), r"imu.csv:5: column 'wy' is nan"),
        ("imu.csv", lambda s: s[:-10], r"imu.csv:\d+: truncated last line"),
        ("imu.csv", replace_line(6, "1403715273287142976,1,2,3,4,5\n"), r"imu.csv:6: expected 7 fields"),
        ("imu.csv", replace_line(6, "1403715273287142976,1,2,x,4,5,6\n"), r"imu.csv:6: column 'wz' is not a number"),
        ("frames.csv", replace_line(3, "0,1403715273314142976\n"), r"frames.csv:3: column 'frame' repeats"),
        ("frames.csv", replace_line(3, "1,1403715273264142976\n"), r"frames.csv:3: column 't_ns' repeats"),
        ("observations.csv", replace_line(3, "0,0,0,1,2\n"), r"observations.csv:3: landmark 0 observed twice by camera 0 in frame 0"),
        ("observations.csv", replace_line(3, "0,0,2,1,2\n"), r"observations.csv:3: camera 2 of landmark 0 is not in calibration.yaml \(cameras 0..1\)"),
        ("observations.csv", lambda s: s.rsplit("\n", 2)[0] + "\n99,1,0,1,1\n", r"observations.csv:\d+: frame 99 is not in frames"),
        ("observations.csv", replace_line(2, "0,0,0,nan,1\n"), r"observations.csv:2: column 'u' is nan"),
        ("observations.csv", replace_line(1, "#frame,landmark,u0,v0,u1,v1\n"), r"observations.csv:1: header has 6 columns, expected 5"),
        ("stream.yaml", lambda s: s.replace("version: 2", "version: 3"), r"format version 3 is not supported \(this slamlens reads versions 1, 2\)"),
        ("calibration.yaml", lambda s: s.replace("intrinsics:", "intrinsix:", 1), r"missing field 'cameras\[0\]\.intrinsics'"),
        ("calibration.yaml", lambda s: s.replace("gyroscope_random_walk", "gyro_rw"), r"missing field 'imu\.gyroscope_random_walk'"),
        ("calibration.yaml", lambda s: s.replace("pixel_sigma", "px_sigma"), r"missing field 'pixel_sigma'"),
        ("stream.yaml", lambda s: s.replace("t0_ns", "t_zero"), r"stream.yaml: missing field 't0_ns'"),
        ("groundtruth_states.csv", replace_line(3, "1,2\n"), r"groundtruth_states.csv:3: expected 17 fields"),
        ("frames.csv", replace_line(1, "#t_ns,frame\n"), r"frames.csv:1: header columns t_ns,frame differ"),
        ("frames.csv", lambda s: s.split("\n", 1)[1], r"frames.csv:1: missing header line '#frame,t_ns'"),
        ("initial_state.yaml", lambda s: s.replace("b_a:", "b_x:", 1), r"initial_state.yaml: missing field 'b_a'"),
    ],
)  # fmt: skip
def test_malformed_files_name_file_line_and_problem(tmp_path, name, edit, message):
    write_example(tmp_path)
    corrupt(tmp_path, name, edit)
    with pytest.raises(InputFileError, match=message):
        stream = Stream.open(tmp_path)
        list(stream)
        stream.groundtruth_states  # noqa: B018 - the read is the test
        stream.initial_state  # noqa: B018


def test_integer_overflow_and_spaces(tmp_path):
    write_example(tmp_path)
    corrupt(tmp_path, "frames.csv", replace_line(2, "0, 99999999999999999999\n"))
    with pytest.raises(InputFileError, match=r"frames.csv:2: column 't_ns' does not fit in int64"):
        Stream.open(tmp_path)
    corrupt(tmp_path, "frames.csv", replace_line(2, "0, 1403715273264142976\n"))  # spaces are accepted
    assert Stream.open(tmp_path).frame_times_ns[0] == 1403715273264142976


def test_files_get_normal_permissions(tmp_path):
    write_example(tmp_path)
    import os

    mask = os.umask(0)
    os.umask(mask)
    assert (tmp_path / "imu.csv").stat().st_mode & 0o777 == 0o666 & ~mask  # as open() would make it, not 0600


def test_right_only_and_three_camera_observations_round_trip(tmp_path):
    cal = calibration()
    cal.cameras.append(cal.cameras[1])
    with StreamWriter(tmp_path, cal) as w:
        w.add_imu([T0], [[0, 0, 0]], [[0, 0, 9.81]])
        nan = [np.nan, np.nan]
        # landmark 7: right camera only; 8: cameras 0 and 2; 9: all three.
        w.add_frame(T0 + 1, [7, 8, 9], [nan, [1, 2], [3, 4]], [[5, 6], nan, [7, 8]], [nan, [9, 10], [11, 12]])
        w.add_frame(T0 + 2, [7], None, [[13, 14]])
    assert (tmp_path / "observations.csv").read_text().splitlines()[:3] == [
        "#frame,landmark,camera,u,v", "0,7,1,5.000000,6.000000", "0,8,0,1.000000,2.000000"]
    stream = Stream.open(tmp_path)
    assert stream.num_cameras == 3 and stream.header["observations"] == 7
    first, second = list(stream)
    np.testing.assert_array_equal(first.landmark_ids, [7, 8, 9])
    np.testing.assert_array_equal(first.seen, [[False, True, False], [True, False, True], [True, True, True]])
    np.testing.assert_array_equal(first.uv[2], [[3, 4], [7, 8], [11, 12]])
    np.testing.assert_array_equal(second.uv[0, 1], [13, 14])
    assert first.num_pixels == 6 and second.num_pixels == 1


def test_writer_rejects_a_landmark_without_any_pixel(tmp_path):
    w = StreamWriter(tmp_path, calibration())
    with pytest.raises(ValueError, match="landmark 4 of frame 0 has no pixel in any camera"):
        w.add_frame(T0, [3, 4], [[1, 1], [np.nan, np.nan]], [[2, 2], [np.nan, np.nan]])
    with pytest.raises(ValueError, match="pixels of 3 cameras, the calibration has 2"):
        w.add_frame(T0, [3], [[1, 1]], [[1, 1]], [[1, 1]])


def as_version_1(path):
    """Rewrite a stream written by StreamWriter (stereo, every landmark seen by the left camera) in format 1."""
    frames = list(Stream.open(path))
    lines = ["#frame,landmark,u0,v0,u1,v1\n"]
    for f in frames:
        for lid, (left, right) in zip(f.landmark_ids, f.uv, strict=True):
            lines.append(f"{f.index},{lid},{left[0]:.6f},{left[1]:.6f},{right[0]:.6f},{right[1]:.6f}\n")
    (path / "observations.csv").write_text("".join(lines))
    header = yaml.safe_load((path / "stream.yaml").read_text())
    header.update(version=1, observations=len(lines) - 1)  # version 1 counted rows = landmarks per frame
    (path / "stream.yaml").write_text(yaml.safe_dump(header, sort_keys=False))
    return frames


def test_version_1_streams_are_read_as_per_camera_rows(tmp_path):
    write_example(tmp_path)
    expected = as_version_1(tmp_path)
    assert "u0,v0,u1,v1" in (tmp_path / "observations.csv").read_text().splitlines()[0]
    stream = Stream.open(tmp_path)
    assert stream.version == 1
    for frame, want in zip(stream, expected, strict=True):
        np.testing.assert_array_equal(frame.landmark_ids, want.landmark_ids)
        np.testing.assert_allclose(frame.uv, want.uv, atol=1e-12, equal_nan=True)
    corrupt(tmp_path, "observations.csv", replace_line(3, "0,1,1,2,3,nan\n"))
    with pytest.raises(InputFileError, match=r"observations.csv:3: u1 and v1 must both be numbers"):
        list(Stream.open(tmp_path))
