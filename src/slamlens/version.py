"""Which code is running: the package version and, when it runs from a git checkout, the commit.

Every table, every run's ``run.json`` and every reproduction's ``done`` marker records both, so a table assembled
from cached runs can say which code made each of them.
"""

import subprocess
from functools import lru_cache
from pathlib import Path

from slamlens import __version__

__all__ = ["__version__", "describe_checkout", "git_commit"]


# What the package is built from; a modified results/ or README does not make a run "dirty".
CODE_PATHS = ("src", "cpp", "CMakeLists.txt", "pyproject.toml")


def _git(directory, *args):
    out = subprocess.run(["git", *args], capture_output=True, text=True, timeout=10, cwd=directory)
    return out.stdout.strip() if out.returncode == 0 else None


def describe_checkout(directory):
    """The short commit of the git checkout holding ``directory``, ``-dirty`` appended when tracked code files
    (CODE_PATHS) differ from it, or None outside a checkout (or without git)."""
    try:
        commit = _git(directory, "rev-parse", "--short=7", "HEAD")
        if not commit:
            return None
        changed = _git(directory, "status", "--porcelain", "--untracked-files=no", "--",
                       *(f":(top){p}" for p in CODE_PATHS))  # fmt: skip
        return commit + ("-dirty" if changed else "")
    except (OSError, subprocess.SubprocessError):
        return None


@lru_cache(maxsize=1)
def git_commit():
    """describe_checkout of the package's own folder (a venv inside the checkout counts). With a non-editable
    install the code that runs is the one last installed (``make install`` reinstalls when a source changes),
    which the checkout's commit names only if it was installed after the last checkout."""
    return describe_checkout(Path(__file__).parent)
