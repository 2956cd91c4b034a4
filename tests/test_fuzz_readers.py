"""Fuzzing the stream and EuRoC readers: random byte edits of a valid stream's files and of a EuRoC folder's
text files are either read or refused with an InputFileError naming the edited file -- never another exception
(IndexError, UnicodeDecodeError, KeyError, ...) and never a hang (hypothesis' deadline bounds each example)."""

import shutil
from datetime import timedelta
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from slamlens.datasets.euroc import read_euroc
from slamlens.io.errors import InputFileError
from slamlens.io.stream import Stream

STREAM_FILES = ("stream.yaml", "calibration.yaml", "imu.csv", "frames.csv", "observations.csv",
                "groundtruth_states.csv", "initial_state.yaml")  # fmt: skip
EUROC_FILES = ("mav0/imu0/data.csv", "mav0/imu0/sensor.yaml", "mav0/cam0/sensor.yaml", "mav0/cam0/data.csv",
               "mav0/cam1/data.csv")  # fmt: skip
BYTES = st.sampled_from([b"\xff", b"\x00", b",", b"\n", b"-", b"nan", b"1e400", b"9" * 25, b"#", b" ", b":", b"'"])
EDITS = st.lists(st.tuples(st.floats(0.0, 1.0), st.integers(0, 3), BYTES), min_size=1, max_size=4)
FUZZ = settings(max_examples=40, deadline=timedelta(seconds=20), derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])  # fmt: skip


def _mutate(path, edits):
    data = bytearray(path.read_bytes())
    for where, remove, insert in edits:
        k = int(where * max(len(data) - 1, 0))
        data[k:k + remove] = insert
    path.write_bytes(bytes(data))


@pytest.fixture(scope="module")
def stream_source(tmp_path_factory):
    from estimator_streams import replay_stream

    return replay_stream(tmp_path_factory.mktemp("fuzz") / "stream", duration=0.5, landmarks=10)


def _read_stream(folder):
    stream = Stream.open(folder)
    for _ in stream:
        pass
    stream.groundtruth_states  # noqa: B018 - the read is the test
    stream.initial_state  # noqa: B018


@FUZZ
@given(name=st.sampled_from(STREAM_FILES), edits=EDITS)
def test_stream_reader_refuses_cleanly(stream_source, tmp_path_factory, name, edits):
    folder = tmp_path_factory.mktemp("case") / "stream"
    shutil.copytree(stream_source, folder)
    _mutate(folder / name, edits)
    try:
        _read_stream(folder)
    except InputFileError as exc:
        assert Path(exc.path).name in (name, "stream")  # names the edited file (or the folder)
        assert str(exc).strip()


@FUZZ
@given(name=st.sampled_from(EUROC_FILES), edits=EDITS)
def test_euroc_reader_refuses_cleanly(v101_head, tmp_path_factory, name, edits):
    folder = tmp_path_factory.mktemp("euroc")
    for part in ("imu0", "cam0", "cam1"):
        (folder / "mav0" / part).mkdir(parents=True)
        for file in ("sensor.yaml", "data.csv"):
            source = v101_head / "mav0" / part / file
            lines = source.read_bytes().splitlines(keepends=True)
            (folder / "mav0" / part / file).write_bytes(b"".join(lines[:200]))  # a short head is enough
        if part != "imu0":
            (folder / "mav0" / part / "data").symlink_to(v101_head / "mav0" / part / "data")
    _mutate(folder / name, edits)
    try:
        read_euroc(folder)
    except InputFileError as exc:
        assert Path(exc.path).name in (Path(name).name, "mav0", folder.name, "data"), exc
