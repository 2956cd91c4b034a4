"""``slamlens compare``: presets x charts x FEJ on the same cached streams, one table, skips with their reason."""

import csv
import json
import re

from slamlens.cli.main import main
from slamlens.experiments.compare import combinations, parse_presets


def _rows(path):
    lines = [line for line in path.read_text().splitlines() if not line.startswith("#")]
    return list(csv.DictReader(lines))


def test_identical_combinations_run_once_and_name_their_preset():
    combos = combinations(["fls", "ri-fls", "fej-fls"], ["traditional", "right_invariant"], ["off", "on"],
                          ["gtsam-inc-fls"])  # fmt: skip
    presets = [c for c in combos if not c.is_peer]
    assert len(presets) == 4  # ri-fls and fej-fls are fls with one of the axes' settings
    same = {(c.chart, c.fej): c.same_as for c in presets}
    assert same[("traditional", "off")] == ("fls",)
    assert same[("right_invariant", "off")] == ("ri-fls",)
    assert same[("traditional", "on")] == ("fej-fls",)
    assert same[("right_invariant", "on")] == ()
    assert combos[-1].is_peer and combos[-1].estimator == "gtsam-inc-fls"
    assert "batch" in parse_presets("all")


def test_batch_runs_on_the_first_streams_and_its_rows_say_so(tmp_path):
    out = tmp_path / "cmp"
    assert main(["compare", "--quick", "--scenes", "torus", "--presets", "batch,msckf", "--charts", "traditional",
                 "--fej", "off", "--batch-runs", "1", "--out", str(out), "--jobs", "1", "--no-progress"]) == 0
    by = {r["estimator"]: r for r in _rows(out / "compare.csv")}
    assert by["batch"]["runs ok"] == "1/1" and "on the first 1 of the 2 streams" in by["batch"]["note"]
    assert by["msckf"]["runs ok"] == "2/2" and "first" not in by["msckf"]["note"]
    assert len(list((out / "runs" / "batch").iterdir())) == 1 and len(list((out / "runs" / "msckf").iterdir())) == 2
    assert main(["compare", "--quick", "--batch-runs", "0", "--out", str(out)]) == 1


def test_bad_axes_and_scenes_are_named(capsys, tmp_path):
    assert main(["compare", "--scenes", "tours", "--quick", "--out", str(tmp_path)]) == 1
    assert "unknown scene 'tours'" in capsys.readouterr().err
    assert main(["compare", "--charts", "invariant", "--quick", "--out", str(tmp_path)]) == 1
    assert "--charts: unknown value 'invariant'" in capsys.readouterr().err


def test_quick_comparison_writes_the_table_and_figures_and_resumes(tmp_path):
    out = tmp_path / "cmp"
    args = ["compare", "--quick", "--scenes", "torus,torus-stereo", "--presets", "ekf,msckf", "--charts",
            "traditional,right_invariant", "--fej", "off,on", "--out", str(out), "--jobs", "1", "--no-progress"]
    assert main(args) == 0
    rows = _rows(out / "compare.csv")
    assert len(rows) == 2 * 2 * 2 * 2  # scenes x presets x charts x fej
    by = {(r["scene"], r["estimator"], r["chart"], r["fej"]): r for r in rows}
    # A window of one state on a mono camera is refused by the engine's validation, with its message.
    mono_ekf = by[("torus", "ekf", "traditional", "off")]
    assert mono_ekf["runs ok"] == "skipped" and "window of one state" in mono_ekf["note"]
    assert by[("torus", "ekf", "traditional", "off")]["preset"] == "ekf"
    for scene in ("torus", "torus-stereo"):
        for chart in ("traditional", "right_invariant"):
            for fej in ("off", "on"):
                r = by[(scene, "msckf", chart, fej)]
                assert r["runs ok"] == "2/2", r  # pose clones take every chart
                assert float(r["ATE mean [m]"]) < 0.5
                assert float(r["CPU ms/frame median"]) > 0.0
                assert r["consistent"].startswith(("in", "out"))
                # The row links the slamlens report page of its two runs.
                link = re.fullmatch(r"\[report\]\((reports/[^)]+\.html)\)", r["report"])
                page = (out / link.group(1)).read_text()
                assert page.count("<summary>") == 2 and '<figure id="nees">' in page
    assert mono_ekf["report"] == ""
    assert by[("torus-stereo", "ekf", "right_invariant", "on")]["runs ok"] == "2/2"
    for name in ("compare.md", "pareto_torus.png", "pareto_torus-stereo.png", "nees_position_torus.png",
                 "nees_orientation_torus-stereo.png"):
        assert (out / name).stat().st_size > 0, name
    assert "skipped: " in (out / "compare.md").read_text()
    # Resumable: a second invocation finds every stream and run cached.
    done = sorted((out / "runs").rglob("done"))
    stamps = [json.loads(p.read_text())["seconds"] for p in done]
    mtimes = [p.stat().st_mtime_ns for p in done]
    assert main(args) == 0
    assert [p.stat().st_mtime_ns for p in done] == mtimes and len(stamps) == 8 + 16  # msckf mono, both stereo
