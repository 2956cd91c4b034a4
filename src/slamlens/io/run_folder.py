"""A run folder written as a transaction: one writer at a time, built in a hidden sibling folder, put in place
only when complete.

``RunFolderTransaction(run_dir)`` takes the lock ``.NAME.lock`` beside ``run_dir`` (a second writer is refused
with :class:`RunFolderBusy`, naming the process that holds it), removes what an earlier killed writer left
(``.NAME.partial-*`` folders, and a ``.NAME.previous-*`` folder that was being replaced), and gives a fresh
``.NAME.partial-*`` folder to write into (:attr:`path`). :meth:`commit` replaces ``run_dir`` by it: the earlier
folder is renamed aside, the new one renamed into place, and the earlier one removed. Files in the earlier folder
that are not part of a run (anything but the run files and hidden temporary files, e.g. a reproduction's
``spec.json``) are carried over. Anything short of ``commit`` (an exception, a kill, a full disk) leaves
``run_dir`` as it was.
"""

import contextlib
import errno
import fcntl
import os
import shutil
import signal
import tempfile
from pathlib import Path

from slamlens.io.atomic import current_umask


class RunFolderBusy(OSError):
    """Another process holds the run folder's lock."""


# The signals that end a run with a message (the CLI turns them into exceptions); held back while the folder
# is swapped so an interrupt never leaves the run folder renamed aside.
_DEFERRED_SIGNALS = {signal.SIGINT, signal.SIGTERM}


class RunFolderTransaction:
    """``with RunFolderTransaction(run_dir, run_files) as tx: write into tx.path; tx.commit()``.

    ``run_files``: the names a run writes (they are not carried over from an earlier run)."""

    def __init__(self, run_dir, run_files):
        self.run_dir = Path(run_dir)
        self.run_files = frozenset(run_files)
        self.committed = False
        parent = self.run_dir.parent
        parent.mkdir(parents=True, exist_ok=True)
        self._lock = _acquire_lock(parent / f".{self.run_dir.name}.lock", self.run_dir)
        try:
            self._clean_stale()
            self.path = Path(tempfile.mkdtemp(prefix=f".{self.run_dir.name}.partial-", dir=parent))
            os.chmod(self.path, 0o777 & ~current_umask())  # mkdtemp makes 0700; the run folder gets what mkdir gives
        except BaseException:
            _release_lock(self._lock)
            raise

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        self.close()
        if isinstance(exc, OSError) and not isinstance(exc, RunFolderBusy):
            kept = "the previous run there is kept" if self.run_dir.exists() else "nothing was written"
            where = f" ({exc.filename})" if exc.filename else ""
            raise OSError(exc.errno, f"writing the run folder {self.run_dir} failed: {exc.strerror or exc}{where}; "
                          f"{kept}") from exc  # fmt: skip
        return False

    def _siblings(self, kind):
        return sorted(self.run_dir.parent.glob(f".{self.run_dir.name}.{kind}-*"))

    def _clean_stale(self):
        """What a killed writer left: its partial folder, and an earlier run it had renamed aside (put back if
        the new one never reached its place, else removed with its non-run files carried over)."""
        for partial in self._siblings("partial"):
            shutil.rmtree(partial, ignore_errors=True)
        for previous in self._siblings("previous"):
            if not self.run_dir.exists():
                os.rename(previous, self.run_dir)
            else:
                self._carry_over(previous)
                shutil.rmtree(previous, ignore_errors=True)

    def _carry_over(self, old):
        for entry in old.iterdir():
            name = entry.name
            if name in self.run_files or (name.startswith(".") and name.endswith(".tmp")):
                continue
            if not (self.run_dir / name).exists():
                os.rename(entry, self.run_dir / name)

    def commit(self):
        """Put the written folder in place of ``run_dir`` (see the module docstring)."""
        _fsync_folder(self.path)
        previous = None
        mask = signal.pthread_sigmask(signal.SIG_BLOCK, _DEFERRED_SIGNALS)
        try:
            if self.run_dir.exists() or self.run_dir.is_symlink():
                if not self.run_dir.is_dir() or self.run_dir.is_symlink():
                    raise NotADirectoryError(errno.ENOTDIR, "exists and is not a folder", str(self.run_dir))
                previous = self.run_dir.with_name(f".{self.run_dir.name}.previous-{os.getpid()}")
                os.rename(self.run_dir, previous)
            os.rename(self.path, self.run_dir)
            self.committed = True
            _fsync_folder(self.run_dir.parent, files=False)
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        if previous is not None:
            self._carry_over(previous)
            shutil.rmtree(previous, ignore_errors=True)

    def close(self):
        """Remove the partial folder if it was not committed, and release the lock."""
        if self._lock is None:
            return
        try:
            if not self.committed:
                shutil.rmtree(self.path, ignore_errors=True)
        finally:
            _release_lock(self._lock)
            self._lock = None


def _acquire_lock(lock_path, run_dir):
    """An exclusive ``flock`` on ``lock_path`` (which holds the owner's pid); RunFolderBusy if it is held."""
    while True:
        fd = os.open(lock_path, os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            owner = _read_owner(fd)
            os.close(fd)
            raise RunFolderBusy(errno.EBUSY, f"another slamlens process{owner} is writing this run folder; wait "
                                "for it to finish or choose another --out", str(run_dir)) from None  # fmt: skip
        except BaseException:
            os.close(fd)
            raise
        # The holder before us may have removed the lock file after we opened it: lock the file now at the path.
        try:
            same = os.fstat(fd).st_ino == os.stat(lock_path).st_ino
        except FileNotFoundError:
            same = False
        if same:
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.getpid()}\n".encode())
            return fd, lock_path
        os.close(fd)


def _read_owner(fd):
    with contextlib.suppress(OSError, ValueError):
        pid = int(os.pread(fd, 32, 0).decode().strip())
        return f" (pid {pid})"
    return ""


def _release_lock(lock):
    fd, lock_path = lock
    with contextlib.suppress(FileNotFoundError):
        os.unlink(lock_path)
    os.close(fd)


def _fsync_folder(path, files=True):
    """Flush a folder's entries (and its files) to disk, so the rename that publishes it publishes whole files."""
    for entry in Path(path).iterdir() if files else ():
        if entry.is_file():
            with open(entry, "rb") as f:
                os.fsync(f.fileno())
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
