"""Outliers and undetermined landmarks are routine: the issue's reproduction (2 % outliers on a 10 s built-in
replay with 60 landmarks per frame, which ended every preset but msckf with 'landmark elimination (Schur
complement): not positive definite in the directions of variable(s) [1125899906842655]') completes with every
preset; an undetermined landmark is dropped and counted (health.csv and run.json), and a failure names things in
the user's terms."""

import numpy as np
import pytest

from slamlens.cli.main import main
from slamlens.estimators.presets import PRESETS
from slamlens.io.run_output import read_run_output


@pytest.fixture(scope="module")
def outlier_stream(tmp_path_factory):
    out = tmp_path_factory.mktemp("outliers") / "stream"
    assert main(["simulate", "euroc-replay", "--builtin", "--duration", "10", "--landmarks-per-frame", "60",
                 "--outlier-rate", "0.02", "--out", str(out), "--quiet"]) == 0  # fmt: skip
    return out


@pytest.mark.parametrize("preset", sorted(PRESETS))
def test_two_percent_outliers_every_preset_completes(outlier_stream, tmp_path, preset):
    out = tmp_path / "run"
    code = main(["run", str(outlier_stream), "--estimator", preset, "--out", str(out), "--no-progress"])
    run = read_run_output(out)
    assert code == 0 and run.info["status"] in ("ok", "degraded"), run.info["message"]
    assert len(run.states) == 201
    health = run.info["health"]
    assert health["landmarks_rejected"] > 0  # the outliers were seen and gated
    rows = np.genfromtxt(out / "health.csv", delimiter=",", names=True, dtype=None, encoding="utf-8",
                         comments=None, deletechars="")  # fmt: skip
    assert rows.size == 201
    assert int(rows["undetermined"].sum()) == health["landmarks_undetermined_dropped"]
    assert int(rows["rejected"].sum()) == health["landmarks_rejected"]
