"""benchmarks/fls_vs_gtsam.py: the summary's ratios are against GTSAM's time with its covariance query (the work
the engine always does), and a run on a short torus gives both sides' per-frame CPU with the peer's marginal
query counted on its side only."""

import numpy as np
import pytest

from benchmark_scripts import load_benchmark

bench = load_benchmark("fls_vs_gtsam")


def _result(estimator, cpu_ms, covariance_ms, ate):
    cpu = np.asarray(cpu_ms, dtype=float) * 1e-3
    return dict(scene="torus", stream="torus seed 0", estimator=estimator, cpu=cpu,
                cpu_with_covariance=cpu + np.asarray(covariance_ms, dtype=float) * 1e-3, ate=ate)  # fmt: skip


def test_ratios_are_against_the_peer_with_its_covariance():
    results = [_result("fls", [1.0, 1.0, 4.0], [0.0, 0.0, 0.0], 0.09),
               _result(bench.PEER, [2.0, 2.0, 2.0], [2.0, 2.0, 2.0], 0.06)]  # fmt: skip
    rows = {row[1]: dict(zip(bench.SUMMARY_HEADER, row)) for row in bench.summary_rows(results, ["fls", bench.PEER])}
    peer, fls = rows[bench.PEER], rows["fls"]
    assert peer["CPU median [ms] (no cov.)"] == 2.0 and peer["CPU median [ms] (with cov.)"] == 4.0
    assert fls["median / GTSAM"] == 0.25  # 1 ms against 4, not against the bare update's 2
    assert fls["mean / GTSAM"] == 0.5
    assert fls["ATE / GTSAM"] == 1.5
    assert peer["median / GTSAM"] == peer["mean / GTSAM"] == peer["ATE / GTSAM"] == 1.0


def test_repeated_rounds_keep_the_least_loaded_one():
    quiet = (np.array([1.0, 1.0, 9.0]), np.array([1.0, 1.0, 9.0]), 0.05)  # median 1, one slow frame
    loaded = (np.array([2.0, 2.0, 2.0]), np.array([2.0, 2.0, 2.0]), 0.05)  # median 2, mean lower
    assert bench.least_loaded([loaded, quiet]) is quiet
    assert bench.least_loaded([quiet]) is quiet


def test_a_short_torus_run_times_both_sides(tmp_path):
    pytest.importorskip("gtsam")
    from slamlens.sim.torus import simulate_torus

    stream = tmp_path / "torus"
    simulate_torus(stream, seed=0, duration=2.0, progress=False)
    cpu, with_cov, ate = bench.run_estimator(bench.PEER, stream, tmp_path / "peer", [])
    assert len(cpu) == 21 and np.all(with_cov > cpu)  # the marginal query is timed on every frame
    assert 0.0 < ate < 0.5
    cpu, with_cov, ate = bench.run_estimator("fls", stream, tmp_path / "fls", [])
    assert len(cpu) == 21 and np.array_equal(cpu, with_cov)  # the engine's covariance is inside its frame
    assert 0.0 < ate < 0.5
