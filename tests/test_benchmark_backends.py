"""The back-end benchmark's bookkeeping with a registered stand-in back end (no timing is asserted)."""

import numpy as np
import pytest

from slamlens.io.run_output import RunInfo, write_run_output
from slamlens.io.states import NavStates

from benchmark_scripts import load_benchmark



@pytest.fixture(scope="module")
def bench():
    return load_benchmark("backends")


def fake_backend(seconds, offset_m):
    """A back end writing the ground truth shifted by ``offset_m`` along x at every pose (ATE after posyaw
    alignment: 0, since a constant shift is aligned away; after 'none': offset_m) with fixed timings."""

    def run(name, stream_dir, out_dir, settings):
        n = 50
        t_ns = np.arange(n, dtype=np.int64) * 100_000_000
        p = np.column_stack([np.cos(0.1 * np.arange(n)), np.sin(0.1 * np.arange(n)), np.zeros(n)])
        q = np.tile([1.0, 0, 0, 0], (n, 1))
        zeros = np.zeros((n, 3))
        truth = NavStates(t_ns, p, q, zeros, zeros, zeros)
        est = NavStates(t_ns, p + [offset_m, 0, 0], q, zeros, zeros, zeros)
        timing = {"per_frame_seconds": [seconds] * n, "update_seconds": [seconds / 2] * n}
        write_run_output(out_dir, RunInfo(estimator=name), states=est, timing=timing, groundtruth=truth)
        return type("Result", (), {"ok": True})()

    return run


def test_registry_rows_ratios_and_table(bench, tmp_path):
    bench.register_backend("fake-a", fake_backend(0.002, 0.1))
    bench.register_backend("fake-b", fake_backend(0.006, 0.3))
    rows = bench.benchmark(tmp_path / "unused-stream", ["fake-a", "fake-b"], tmp_path, reference="fake-a",
                           align="none")  # fmt: skip
    a, b = rows
    assert a["per_frame"]["total_s"] == pytest.approx(0.1) and b["per_frame"]["median_ms"] == pytest.approx(6.0)
    assert a["ate_m"] == pytest.approx(0.1) and b["ate_m"] == pytest.approx(0.3)
    assert b["ratio_backend"] == pytest.approx(3.0) and b["ratio_update"] == pytest.approx(3.0)
    assert b["ratio_ate"] == pytest.approx(3.0) and a["ratio_ate"] == pytest.approx(1.0)
    assert a["adapter"] is None  # absent timing keys are shown as "-"
    table = bench.format_table(rows, "fake-a").splitlines()
    assert len(table) == 4 and all(line.count("|") == table[0].count("|") for line in table)
    assert "| fake-b | ok | 50 | 6.00 |" in table[3]


def test_unknown_backend_is_named(bench, tmp_path):
    with pytest.raises(ValueError, match="unknown back end"):
        bench.benchmark(tmp_path, ["nope"], tmp_path)
