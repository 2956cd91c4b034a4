"""The scaling, MSCKF-target and memory benchmarks run at toy size and write well-formed outputs (no timing is
asserted: only that the tables have the requested rows, the numbers are finite and the files exist)."""

import csv
import math

import numpy as np
import pytest

from benchmark_scripts import load_benchmark


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


def assert_outputs(out, stem, png=None):
    for name in (f"{stem}.md", f"{stem}.csv", png or f"{stem}.png"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    assert (out / (png or f"{stem}.png")).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    return read_csv(out / f"{stem}.csv")


def test_log_log_slope_recovers_a_power_law():
    common = load_benchmark("bench_common")
    x = np.array([5.0, 10.0, 20.0, 40.0])
    assert common.log_log_slope(x, 3.0 * x**2.5) == pytest.approx(2.5, abs=1e-12)
    assert math.isnan(common.log_log_slope([10.0, 10.0], [1.0, 2.0]))  # one distinct size: no slope


def test_scaling_rows_match_the_requested_sizes(tmp_path):
    scaling = load_benchmark("scaling")
    out = tmp_path / "out"
    scaling.main(["--out", str(out), "--landmarks", "20,40", "--windows", "3,5", "--lengths", "6,12",
                  "--frames", "3", "--horizon", "0.2", "--quiet"])  # fmt: skip
    rows = assert_outputs(out, "scaling")
    got = {(r["sweep"], r["preset"]): [] for r in rows}
    for r in rows:
        got[(r["sweep"], r["preset"])].append(int(r["size"]))
        assert r["failure"] == "", r
        assert int(r["frames timed"]) == 3
        assert float(r["p90 [ms]"]) >= float(r["median [ms]"]) > 0
        assert math.isfinite(float(r["measured exponent"]))
        assert math.isfinite(float(r["ATE [m]"]))
    assert got == {("landmarks", "swf"): [20, 40], ("landmarks", "fls"): [20, 40], ("window", "swf"): [3, 5],
                   ("window", "fls"): [3, 5], ("length", "batch"): [6, 12]}  # fmt: skip
    expected = {(r["sweep"], r["preset"]): r["expected exponent"] for r in rows}
    assert expected == {("landmarks", "swf"): "2-3", ("landmarks", "fls"): "1", ("window", "swf"): "2-3",
                        ("window", "fls"): "2-3", ("length", "batch"): "1-2"}  # fmt: skip


def test_msckf_udel_gore_reports_both_targets_and_the_ratios(tmp_path, data_dir):
    bench = load_benchmark("msckf_udel_gore")
    out = tmp_path / "out"
    bench.main(["--out", str(out), "--duration", "3", "--landmarks", "30", "--peer", "none", "--quiet"])
    rows = assert_outputs(out, "msckf_udel_gore")
    assert [r["run"] for r in rows] == ["msckf n=11", "msckf n=5"]
    assert [float(r["target median [ms]"]) for r in rows] == [2.0, 1.0]
    for r in rows:
        assert r["status"] == "ok" and int(r["frames"]) == 31  # 3 s at 10 Hz, both ends included
        assert r["meets target"] in ("yes", "no")
        assert float(r["ATE [m]"]) < 0.5  # 3 s of a 1 px, IMU-aided stereo replay: centimetres, not metres
        assert r["per frame / peer"] == ""  # no peer run
    assert float(rows[1]["per frame / msckf n=5"]) == 1.0


def test_memory_long_replay_samples_the_child(tmp_path):
    bench = load_benchmark("memory_long_replay")
    out = tmp_path / "out"
    bench.main(["--out", str(out), "--minutes", "0.05", "--landmarks", "20", "--preset", "msckf",
                "--mode", "engine", "--interval", "0.05"])  # fmt: skip
    (row,) = assert_outputs(out, "memory_long_replay")
    assert row["status"] == "ok" and int(row["frames"]) == 61  # 3 s at 20 Hz
    rss = [float(row[f"VmRSS at {p} % [MB]"]) for p in (25, 50, 75, 100)]
    assert all(10 < v <= float(row["peak of the run [MB]"]) for v in rss)  # a Python process with numpy: > 10 MB
    assert float(row["peak during frames [MB]"]) <= float(row["peak of the run [MB]"])
    assert math.isfinite(float(row["growth [MB / 1000 frames]"]))
    samples = read_csv(out / "memory_samples.csv")
    assert samples and all(int(s["VmHWM_kB"]) >= int(s["VmRSS_kB"]) for s in samples)


def test_status_kb_reads_this_process():
    bench = load_benchmark("memory_long_replay")
    status = bench.status_kb()
    assert status["VmHWM"] >= status["VmRSS"] > 0
    assert bench.status_kb(pid=2**22 + 7) == {}  # no such process (beyond the default pid_max)
