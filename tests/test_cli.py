"""The slamlens command: help lists the subcommands; run and demo work end to end on simulated data."""

import subprocess
import sys

from slamlens.cli.main import COMMAND_MODULES, main
from slamlens.eval import absolute_trajectory_error
from slamlens.io.run_output import read_run_output


def test_help_lists_every_subcommand(capsys):
    try:
        main(["--help"])
    except SystemExit as exc:
        assert exc.code == 0
    out = capsys.readouterr().out
    for name in COMMAND_MODULES:
        assert name in out


def test_simulate_then_run_a_preset_and_a_peer_from_the_command_line(tmp_path):
    stream = tmp_path / "torus"
    assert main(["simulate", "torus", "--out", str(stream), "--duration", "4", "--quiet"]) == 0
    for estimator in ("ri-fls", "gtsam-inc-fls"):
        run_dir = tmp_path / estimator
        args = ["run", str(stream), "--estimator", estimator, "--out", str(run_dir), "--no-progress"]
        if estimator.startswith("gtsam"):
            args += ["--set", "lag_s=1.0"]
        assert main(args) == 0
        out = read_run_output(run_dir)
        assert out.info["status"] == "ok" and len(out.trajectory) == 41
        assert out.covariance is not None


def test_window_of_one_filters_run_on_a_stereo_torus_from_the_command_line(tmp_path):
    # P2's torus is mono, where ekf/iekf are refused (engine_settings.cpp); with a right camera they run.
    # Measured on this 4 s stream (seed 0, 0.11 m baseline, walls 4-15 m away: 3-12 px disparity): ATE 9.4 cm
    # (ekf), 10.8 cm (iekf), against 5.6 cm (swf) and 6.0 cm (msckf) on the same stream; the bound leaves 2.3x.
    stream = tmp_path / "torus"
    assert main(["simulate", "torus", "--out", str(stream), "--duration", "4", "--stereo-baseline", "0.11",
                 "--quiet"]) == 0  # fmt: skip
    for estimator in ("ekf", "iekf"):
        run_dir = tmp_path / estimator
        assert main(["run", str(stream), "--estimator", estimator, "--out", str(run_dir), "--no-progress"]) == 0
        out = read_run_output(run_dir)
        assert out.info["status"] == "ok", out.info["message"]
        ate = absolute_trajectory_error(out.groundtruth.trajectory(), out.trajectory, "none")
        assert ate.translation_rmse_m < 0.25, ate.translation_rmse_m


def test_run_reports_bad_input_clearly(tmp_path, capsys):
    assert main(["run", str(tmp_path), "--estimator", "msckf", "--out", str(tmp_path / "o")]) == 1
    assert "neither a measurement stream" in capsys.readouterr().err
    assert main(["run", str(tmp_path), "--estimator", "kf", "--out", str(tmp_path / "o")]) == 1


def test_console_script_runs_a_short_demo(tmp_path):
    result = subprocess.run([sys.executable, "-m", "slamlens.cli.main", "demo", "--out", str(tmp_path), "--torus-seconds",
                             "4", "--replay-seconds", "2", "--presets", "msckf", "swf", "--no-progress"],
                            capture_output=True, text=True, timeout=300)  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "torus   msckf" in result.stdout and "replay  swf" in result.stdout
    for name in ("demo.md", "demo.csv", "torus_trajectories.png", "replay_nees.png"):
        assert (tmp_path / name).stat().st_size > 0
