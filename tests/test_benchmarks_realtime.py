"""benchmarks/realtime.py: the table judges the 25 ms budget on the 90th percentile, counts every frame over it,
takes the median's ratio to the peer of the same replay, and keeps a failed run as a row with its failure."""

import numpy as np
import pytest

from benchmark_scripts import load_benchmark

bench = load_benchmark("realtime")


def _result(replay, estimator, cpu_ms, ate=0.01, failure=""):
    return dict(replay=replay, estimator=estimator, cpu_ms=np.asarray(cpu_ms, dtype=float), ate=ate, failure=failure)


def test_the_budget_is_judged_on_the_90th_percentile_and_every_frame_over_it_is_counted():
    results = [_result("A", "fls", [10.0] * 9 + [60.0]), _result("A", bench.PEER, [40.0] * 10),
               _result("A", "swf", [30.0] * 10), _result("B", bench.PEER, [10.0] * 10),
               _result("B", "fls", [20.0] * 10)]  # fmt: skip
    rows = {(r[0], r[1]): dict(zip(bench.HEADER, r)) for r in bench.table_rows(results, 25.0)}
    fls = rows[("A", "fls")]
    assert fls["max [ms]"] == 60.0 and fls["frames > budget"] == 1
    assert fls["p90 <= budget"] == "yes"  # one slow frame in ten: the 90th percentile is 15 ms
    assert rows[("A", "swf")]["p90 <= budget"] == "no" and rows[("A", "swf")]["frames > budget"] == 10
    assert fls["median / GTSAM"] == 0.25  # against the peer of its own replay ...
    assert rows[("B", "fls")]["median / GTSAM"] == 2.0  # ... not another's


def test_a_failed_run_is_a_row_with_its_failure():
    results = [_result("A", "swf-drop-shared", [4.0, 5.0], ate=float("nan"), failure="failed: frame 2"),
               _result("A", "okvis-3-5", [], ate=float("nan"), failure="failed: frame 0")]  # fmt: skip
    rows = {r[1]: dict(zip(bench.HEADER, r)) for r in bench.table_rows(results, 25.0)}
    assert rows["swf-drop-shared"]["frames"] == 2 and rows["swf-drop-shared"]["ATE [m]"] is None
    assert rows["swf-drop-shared"]["note"] == "failed: frame 2"
    assert rows["okvis-3-5"]["frames"] == 0 and rows["okvis-3-5"]["note"] == "failed: frame 0"


@pytest.mark.parametrize("text", ["MH_04_difficult:35", "MH_04_difficult:a:40"])
def test_a_replay_window_must_be_name_start_seconds(text):
    with pytest.raises(ValueError):
        bench.parse_replays(text)
