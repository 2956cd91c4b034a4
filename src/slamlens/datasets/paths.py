"""Where the shared EuRoC data is: ``$SLAMLENS_DATA``, else ``../shared/data`` beside the project checkout."""

import os
from pathlib import Path


def shared_data_dir(required=True):
    """The shared data folder, or None (required=False) / FileNotFoundError (required=True) if absent.

    Looks at ``$SLAMLENS_DATA`` first, then for ``../shared/data`` relative to the current folder and each of
    its parents (so it works from the project root, from tests/, and from a clean clone in CI).
    """
    env = os.environ.get("SLAMLENS_DATA")
    if env:
        path = Path(env)
        if path.is_dir():
            return path
        if required:
            raise FileNotFoundError(f"SLAMLENS_DATA={env} is not a folder")
        return None
    here = Path.cwd().resolve()
    for folder in [here, *here.parents]:
        candidate = folder.parent / "shared" / "data"
        if candidate.is_dir():
            return candidate
    if required:
        raise FileNotFoundError("shared data not found: set SLAMLENS_DATA or place it at ../shared/data")
    return None
