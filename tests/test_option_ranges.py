"""Every option is range-checked at parse time with the valid range in the message; stream.yaml's record counts
are compared with the files; a byte that is not UTF-8 is reported with its file, line and offset."""

import re

import pytest
import yaml

from slamlens.cli.main import main
from slamlens.io.errors import InputFileError
from slamlens.io.stream import Stream


@pytest.mark.parametrize("argv, message", [
    (["simulate", "torus", "--duration", "-5"], r"--duration: -5 is not in \(0.0, 86400.0\] s"),
    (["simulate", "torus", "--duration", "1e8"], r"--duration: 1e8 is not in \(0.0, 86400.0\] s"),
    (["simulate", "torus", "--duration", "nan"], r"--duration: nan is not in"),
    (["simulate", "torus", "--stereo-baseline", "-1"], r"--stereo-baseline: -1 is not in \[0.0, 10.0\] m"),
    (["simulate", "euroc-replay", "--builtin", "--duration", "-5"], r"--duration: -5 is not in"),
    (["simulate", "euroc-replay", "--builtin", "--outlier-rate", "2"], r"--outlier-rate: 2 is not in \[0.0, 1.0\]"),
    (["simulate", "euroc-replay", "--builtin", "--track-loss", "1.5"], r"--track-loss: 1.5 is not in \[0.0, 1.0\)"),
    (["simulate", "euroc-replay", "--builtin", "--landmarks-per-frame", "-3"],
     r"--landmarks-per-frame: -3 is not in \[1, 100000\]"),
    (["simulate", "euroc-replay", "--builtin", "--landmarks-per-frame", "2.5"], r"'2.5' is not an integer"),
    (["simulate", "euroc-replay", "--builtin", "--pixel-sigma", "-1"], r"--pixel-sigma: -1 is not in \[0.0, 100.0\] px"),
    (["simulate", "euroc-replay", "--builtin", "--pixel-sigma", "inf"], r"--pixel-sigma: inf is not in"),
    (["simulate", "euroc-replay", "--builtin", "--seed", "-1"], r"--seed: -1 is not in"),
    (["simulate", "euroc-replay", "--builtin", "--start", "-1"], r"--start: -1 is not in \[0.0, inf\) s"),
    (["run", "x", "--estimator", "ekf", "--out", "y", "--max-frames", "0"], r"--max-frames: 0 is not in \[1, inf\)"),
])  # fmt: skip
def test_out_of_range_options_are_refused_at_parse_time(tmp_path, capsys, argv, message):
    argv = [*argv, "--out", str(tmp_path / "out")] if argv[0] == "simulate" else argv
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert re.search(message, err), err
    assert not (tmp_path / "out").exists()


@pytest.fixture
def small_stream(tmp_path):
    from estimator_streams import replay_stream

    return replay_stream(tmp_path / "stream", duration=1.0, landmarks=20)


@pytest.mark.parametrize("name, key", [("observations.csv", "observations"), ("imu.csv", "imu_samples"),
                                       ("frames.csv", "frames")])  # fmt: skip
def test_record_counts_are_checked(small_stream, name, key):
    path = small_stream / name
    lines = path.read_text().splitlines(keepends=True)
    declared = yaml.safe_load((small_stream / "stream.yaml").read_text())[key]
    path.write_text("".join(lines[: len(lines) // 2]))  # half the file missing, the lines whole
    with pytest.raises(InputFileError, match=rf"{name}: holds {len(lines) // 2 - 1} records, but stream.yaml's "
                                             rf"field '{key}' is {declared} "):  # fmt: skip
        Stream.open(small_stream)


def test_non_utf8_byte_names_file_line_and_offset(small_stream):
    path = small_stream / "observations.csv"
    data = bytearray(path.read_bytes())
    lines = data.split(b"\n")
    offset = len(lines[0]) + 1 + len(lines[1]) + 1 + 3  # line 3, column 4
    data[offset] = 0xFF
    path.write_bytes(bytes(data))
    with pytest.raises(InputFileError, match=rf"observations.csv:3: byte 0xff at column 4 \(file offset {offset}\) "
                                             "is not UTF-8"):  # fmt: skip
        list(Stream.open(small_stream))


def test_non_utf8_in_yaml(small_stream):
    path = small_stream / "calibration.yaml"
    path.write_bytes(path.read_bytes().replace(b"cameras", b"cam\xe9ras", 1))
    with pytest.raises(InputFileError, match=r"calibration.yaml:\d+: byte 0xe9 at column \d+"):
        Stream.open(small_stream)
