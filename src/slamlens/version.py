"""Which code is running: the package version and, when it runs from a git checkout, the commit.

Every table, every run's ``run.json`` and every reproduction's ``done`` marker records both, so a table assembled
from cached runs can say which code made each of them.
"""

import subprocess
from functools import lru_cache
from pathlib import Path

from slamlens import __version__

__all__ = ["__version__", "git_commit"]


@lru_cache(maxsize=1)
def git_commit():
    """The short commit of the checkout this package runs from (a venv inside it counts), or None."""
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, timeout=5,
                             cwd=Path(__file__).parent)  # fmt: skip
        return out.stdout.strip() if out.returncode == 0 else None
    except (OSError, subprocess.SubprocessError):
        return None
