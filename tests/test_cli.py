"""The slamlens command: help lists the subcommands; the demo runs and reports honestly."""

import subprocess
import sys

from slamlens.cli.main import COMMAND_MODULES, main


def test_help_lists_every_subcommand(capsys):
    try:
        main(["--help"])
    except SystemExit as exc:
        assert exc.code == 0
    out = capsys.readouterr().out
    for name in COMMAND_MODULES:
        assert name in out


def test_console_script_runs_demo():
    result = subprocess.run([sys.executable, "-m", "slamlens.cli.main", "demo", "--samples", "20"],
                            capture_output=True, text=True, timeout=120)  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "self-check passed" in result.stdout
