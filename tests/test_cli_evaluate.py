"""``slamlens evaluate`` on small generated files: exit codes, JSON, PNG, Markdown and CSV outputs."""

import json

import pytest
from eval_samples import perturbed, smooth_trajectory, states_of
from test_eval_nees import write_mc_runs

from slamlens.cli.main import main
from slamlens.io.run_output import RunInfo, write_run_output
from slamlens.io.tum import write_tum


@pytest.fixture
def files(tmp_path):
    ref = smooth_trajectory(n=600, rate_hz=20.0)
    write_tum(tmp_path / "gt.txt", ref)
    write_tum(tmp_path / "est.txt", perturbed(ref, seed=1))
    write_run_output(tmp_path / "run", RunInfo(estimator="fake"), states_of(perturbed(ref, seed=2)),
                     groundtruth=states_of(ref))  # fmt: skip
    return tmp_path


def run_json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("align", ["se3", "sim3", "posyaw", "none"])
def test_ate_json(files, capsys, align):
    out = run_json(capsys, ["evaluate", "ate", "--ref", str(files / "gt.txt"), "--est", str(files / "est.txt"),
                            "--align", align, "--json"])  # fmt: skip
    assert out["align"] == align and out["pairs"] == 600
    # Noise is 0.05 m per axis, so the RMSE of the 3-D error is about 0.05 sqrt(3) = 0.087 m.
    assert 0.07 < out["translation_rmse_m"] < 0.10


def test_ate_plot_and_results_from_a_run_folder(files, capsys):
    assert main(["evaluate", "ate", "--est", str(files / "run"), "--plot", str(files / "plots"),
                 "--save_results", str(files / "res")]) == 0  # fmt: skip
    assert "translation RMSE" in capsys.readouterr().out
    assert (files / "plots/ate.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "translation_rmse_m" in (files / "res/ate.md").read_text()
    rows = (files / "res/ate.csv").read_text().splitlines()
    assert rows[0] == "t,translation_m,rotation_deg" and len(rows) == 601


def test_rpe_and_drift(files, capsys):
    out = run_json(capsys, ["evaluate", "rpe", "--ref", str(files / "gt.txt"), "--est", str(files / "est.txt"),
                            "--delta", "2", "--json", "--plot", str(files / "p")])  # fmt: skip
    assert out["delta_m"] == 2.0 and out["pairs"] > 5
    assert (files / "p/rpe.png").is_file()
    out = run_json(capsys, ["evaluate", "drift", "--ref", str(files / "gt.txt"), "--est", str(files / "est.txt"),
                            str(files / "run"), "--step", "5", "--json", "--plot", str(files / "p"),
                            "--save_results", str(files / "r")])  # fmt: skip
    assert set(out) == {"est", "run"}
    samples = out["est"]["samples"]
    assert len(samples) > 3 and all(s["distance_m"] >= 5 * k for k, s in enumerate(samples))
    assert (files / "p/drift.png").is_file() and (files / "r/drift.csv").is_file()


def test_nees_command(tmp_path, capsys):
    dirs, _, _ = write_mc_runs(tmp_path, "traditional_global", runs=6, frames=20)
    out = run_json(capsys, ["evaluate", "nees", *map(str, dirs), "--last", "0.3", "--json",
                            "--plot", str(tmp_path / "p"), "--save_results", str(tmp_path / "r")])  # fmt: skip
    assert out["successful"] == 6 and len(out["nees_pose_band95"]) == 2
    assert (tmp_path / "p/nees.png").is_file() and (tmp_path / "p/rmse.png").is_file()
    header = (tmp_path / "r/nees.csv").read_text().splitlines()[0]
    assert header.startswith("t,nees_position,nees_orientation,nees_pose,rmse_position")
    assert main(["evaluate", "nees", *map(str, dirs)]) == 0
    assert "NEES pose" in capsys.readouterr().out


def test_bad_input_exits_with_a_message(files, capsys):
    (files / "bad.txt").write_text("1.0 0 0 0 0 0 0 1\n2.0 0 0\n")
    assert main(["evaluate", "ate", "--ref", str(files / "gt.txt"), "--est", str(files / "bad.txt")]) == 1
    assert "bad.txt:2: expected 8 columns" in capsys.readouterr().err
    assert main(["evaluate", "ate", "--est", str(files / "est.txt")]) == 1
    assert "no reference given" in capsys.readouterr().err
