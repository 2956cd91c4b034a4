"""benchmarks/core_step.py runs and prints its table (on a tiny configuration; timings are not asserted)."""

import subprocess
import sys
from pathlib import Path

BENCHMARK = Path(__file__).resolve().parents[1] / "benchmarks" / "core_step.py"


def test_core_step_benchmark_prints_its_table():
    out = subprocess.run(
        [sys.executable, str(BENCHMARK), "--poses", "6", "--landmarks", "8", "--observations", "2", "--repeats", "1"],
        check=True, capture_output=True, text=True, timeout=120).stdout
    assert "configuration: 6 poses" in out
    for row in ("GN step, landmark Schur + dense Cholesky", "marginalize oldest pose", "covariance of the newest pose"):
        assert row in out
