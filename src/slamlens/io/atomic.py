"""Atomic file output: write to a temporary file in the same folder, then rename over the target.

A reader never sees a half-written file, and an interrupted run leaves the previous file (or none).
"""

import contextlib
import os
import tempfile
from pathlib import Path


def open_temporary(path, mode="w", **open_kwargs):
    """``(file, temporary path)``: a hidden temporary file beside ``path`` that :func:`commit_temporary` renames
    over ``path`` (or :func:`discard_temporary` removes), for outputs written over a long time."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.chmod(tmp, 0o666 & ~current_umask())  # mkstemp makes 0600; give the file the permissions open() would
        return os.fdopen(fd, mode, **open_kwargs), tmp
    except BaseException:
        discard_temporary(None, tmp)
        raise


def commit_temporary(f, tmp, path):
    """Flush, sync and close ``f`` (opened by :func:`open_temporary`), then rename ``tmp`` over ``path``."""
    f.flush()
    os.fsync(f.fileno())
    f.close()
    os.replace(tmp, path)


def discard_temporary(f, tmp):
    """Close ``f`` (if any) and remove ``tmp`` (if still there)."""
    if f is not None:
        f.close()
    with contextlib.suppress(FileNotFoundError):
        os.unlink(tmp)


@contextlib.contextmanager
def atomic_write(path, mode="w", **open_kwargs):
    """Context manager yielding an open file; on success it replaces ``path``, on error it leaves no trace."""
    f, tmp = open_temporary(path, mode, **open_kwargs)
    try:
        with f:
            yield f
            commit_temporary(f, tmp, path)
    except BaseException:
        discard_temporary(f, tmp)
        raise


def current_umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask
