"""Outliers and undetermined landmarks are routine: the issue's reproduction (2 % outliers on a 10 s built-in
replay with 60 landmarks per frame, which ended every preset but msckf with 'landmark elimination (Schur
complement): not positive definite in the directions of variable(s) [1125899906842655]') completes with every
preset; an undetermined landmark is dropped and counted (health.csv and run.json), and a failure names things in
the user's terms."""

import numpy as np
import pytest
import yaml

from estimator_streams import read_health
from slamlens.cli.main import main
from slamlens.estimators.presets import PRESETS
from slamlens.experiments.metrics import run_ate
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
    # The outliers were seen: gated, or (an MSCKF with a wide gate) their tracks refused at triangulation.
    assert health["landmarks_rejected"] + health["tracks_refused"] > 0
    rows = read_health(out)
    assert rows.size == 201
    assert int(rows["undetermined"].sum()) == health["landmarks_undetermined_dropped"]
    assert int(rows["rejected"].sum()) == health["landmarks_rejected"]
    assert int(rows["refused"].sum()) == health["tracks_refused"]
    # A refused track is an outlier's doing on a sound estimate: no more of them than outliers in the stream, and
    # never the share of a frame's tracks that would make it count as lost (running_cost.cpp: 9 per used one).
    outliers = yaml.safe_load((outlier_stream / "stream.yaml").read_text())["meta"]["result"]["outliers"]
    assert health["tracks_refused"] <= outliers
    assert (rows["refused"] < 9 * np.maximum(rows["used"], 1)).all()


@pytest.fixture(scope="module")
def wrong_first_matches_stream(tmp_path_factory):
    """A 5 s built-in replay where a tenth of the tracks start with a wrong (self-consistent stereo) match."""
    from slamlens.experiments.fault_table import make_base_stream
    from slamlens.sim.faults import inject, wrong_first_matches

    base = make_base_stream(tmp_path_factory.mktemp("base") / "stream")
    return base, inject(base, tmp_path_factory.mktemp("wrong") / "stream", wrong_first_matches, rate=0.1)


def _ate(out):
    return read_run_output(out), run_ate(out, "none").translation_rmse_m


@pytest.mark.parametrize("preset", ["swf", "iekf"])
def test_a_wrong_first_match_does_not_make_a_landmark(wrong_first_matches_stream, tmp_path, preset):
    # One stereo view triangulates a wrong match as well as a right one; a landmark needs views from two frames
    # (min_landmark_frames), and a track whose views disagree starts again from its newest view.
    base, wrong = wrong_first_matches_stream
    runs = {}
    for name, stream, extra in (("clean", base, []), ("wrong", wrong, []),
                                ("one frame", wrong, ["--set", "min_landmark_frames=1"])):  # fmt: skip
        out = tmp_path / name.replace(" ", "_")
        main(["run", str(stream), "--estimator", preset, "--out", str(out), "--no-progress", *extra])
        runs[name] = _ate(out)
    (clean, clean_ate), (wrong_run, wrong_ate), (one, one_ate) = runs["clean"], runs["wrong"], runs["one frame"]
    assert wrong_run.info["status"] == "ok", wrong_run.info["message"]
    assert wrong_ate < 2 * clean_ate + 0.02
    # With a single frame's stereo match enough, the same stream is worse (swf: 4.4 m and degraded, iekf: twice
    # the error): the test can fail.
    assert one.info["status"] != "ok" or one_ate > 1.5 * wrong_ate
