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
    """The short commit of the checkout this package runs from (a venv inside it counts), ``-dirty`` appended when
    tracked files differ from it, or None outside a checkout. With a non-editable install the code that runs is
    the one last installed (``make install`` reinstalls when a source changes), which the checkout's commit names
    only if it was installed after the last checkout."""
    try:
        out = subprocess.run(["git", "describe", "--always", "--dirty", "--abbrev=7"], capture_output=True,
                             text=True, timeout=10, cwd=Path(__file__).parent)  # fmt: skip
        return out.stdout.strip() if out.returncode == 0 else None
    except (OSError, subprocess.SubprocessError):
        return None
