"""Writing a run folder frame by frame, so a long run's memory stays flat.

:class:`RunFolderWriter` opens a run-folder transaction (``slamlens.io.run_folder``: the lock, and a hidden
partial folder beside the run folder), appends each frame's state to ``states.csv`` and ``trajectory.txt`` there
and its 15x15 covariance and time stamp to raw binary files; :meth:`RunFolderWriter.finish` streams the raw
covariances into ``covariance.npz`` (the .npy header, then the bytes in chunks), writes ``run.json`` and puts the
folder in place. The folder it writes is the one ``write_run_output`` writes from whole arrays (same files, same
text, same arrays); an exception or interruption before ``finish`` removes the partial folder and leaves the run
folder as it was (an earlier run, complete, or nothing).
"""

import shutil
import zipfile
from pathlib import Path

import numpy as np

from slamlens.io.atomic import atomic_write
from slamlens.io.csv_table import append_rows, write_table
from slamlens.io.run_folder import RunFolderTransaction
from slamlens.io.run_output import (COVARIANCE_FILE, RUN_FILES, STATES_FILE, TRAJECTORY_FILE, CovarianceSeries,
                                    check_run_status, finish_run_folder)  # fmt: skip
from slamlens.io.states import STATE_COLUMNS, STATE_FORMATS, NavStates
from slamlens.io.tum import tum_line

COPY_CHUNK_BYTES = 1 << 22  # raw covariances are copied into the .npz 4 MB at a time


class RunFolderWriter:
    """``with RunFolderWriter(run_dir, estimator, chart) as w: w.append(...) per frame; w.finish(info, ...)``.

    A state row is ``p(3), q_wxyz(4), v(3), b_g(3), b_a(3)``; ``chart`` names the covariances' chart."""

    def __init__(self, run_dir, estimator, chart):
        self.run_dir = Path(run_dir)
        self.estimator = estimator
        self.chart = chart
        self.frames = 0
        self._last_t_ns = None
        self._files = []
        self._tx = RunFolderTransaction(self.run_dir, RUN_FILES)
        try:
            self._states = self._open(STATES_FILE, "w")
            self._trajectory = self._open(TRAJECTORY_FILE, "w")
            self._covariance = self._open(COVARIANCE_FILE + ".covariance", "wb")
            self._times = self._open(COVARIANCE_FILE + ".t", "wb")
            self._write_headers()
        except BaseException as exc:
            self.__exit__(type(exc), exc, None)
            raise

    def _open(self, name, mode):
        f = open(self._tx.path / name, mode)
        self._files.append(f)
        return f

    def open_file(self, name):
        """A text file ``name`` of the run (e.g. health.csv) opened for writing in the partial folder; it is
        put in place with the others by finish()."""
        return self._open(name, "w")

    def _path_of(self, f):
        return Path(f.name)

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        """Close the files; without finish() the partial folder is removed and the run folder stays as it was."""
        for f in self._files:
            f.close()
        self._files = []
        return self._tx.__exit__(exc_type, exc, tb)

    def _write_headers(self):
        write_table(self._states, [c.name for c in STATE_COLUMNS], [], STATE_FORMATS)
        self._trajectory.write(f"# {self.estimator} timestamp tx ty tz qx qy qz qw\n")

    def _check(self, t_ns, row, covariance, index):
        """The checks write_states_csv and CovarianceSeries.validate make on whole arrays, for one
        frame (the time order is checked by append)."""
        one = NavStates(np.array([t_ns]), row[None, 0:3], row[None, 3:7], row[None, 7:10], row[None, 10:13],
                        row[None, 13:16])  # fmt: skip
        one.validate(f"{self.run_dir / STATES_FILE} (frame {index})")
        if covariance is not None:
            series = CovarianceSeries(np.array([t_ns], dtype=np.int64), covariance[None], self.chart)
            series.validate(f"{self.run_dir / COVARIANCE_FILE} (frame {index})")

    def _write_state(self, t_ns, row):
        append_rows(self._states, [np.array([t_ns], dtype=np.int64), *row.reshape(16, 1)], STATE_FORMATS)
        # The same float as NavStates.trajectory(): int64 ns times 1e-9.
        self._trajectory.write(tum_line(np.int64(t_ns) * 1e-9, row[0:3], row[3:7]))

    def append(self, t_ns, state, covariance):
        """One frame: int ``t_ns``, ``state`` (16,), ``covariance`` (15, 15); ValueError on a non-finite,
        non-symmetric or non-positive covariance, a non-unit quaternion, or a time that does not increase."""
        t_ns = int(t_ns)
        row = np.asarray(state, dtype=np.float64).reshape(16)
        covariance = np.asarray(covariance, dtype=np.float64).reshape(15, 15)
        self._check(t_ns, row, covariance, self.frames)
        if self._last_t_ns is not None and t_ns <= self._last_t_ns:
            raise ValueError(f"{self.run_dir / STATES_FILE}: timestamps do not increase at index {self.frames}")
        self._write_state(t_ns, row)
        self._covariance.write(np.ascontiguousarray(covariance, dtype="<f8").tobytes())
        self._times.write(np.int64(t_ns).astype("<i8").tobytes())
        self._last_t_ns = t_ns
        self.frames += 1

    def replace_states(self, states):
        """Rewrite every frame's state (e.g. a batch run's smoothed estimates): ``states`` (frames, 16) in frame
        order; the covariances and times stay."""
        states = np.asarray(states, dtype=np.float64).reshape(-1, 16)
        if states.shape[0] != self.frames:
            raise ValueError(f"replace_states: {states.shape[0]} states for {self.frames} frames")
        self._times.flush()
        t_ns = np.fromfile(self._path_of(self._times), dtype="<i8")
        for f in (self._states, self._trajectory):
            f.seek(0)
            f.truncate()
        self._write_headers()
        for k in range(self.frames):
            self._check(int(t_ns[k]), states[k], None, k)
            self._write_state(int(t_ns[k]), states[k])

    def finish(self, info, timing=None, groundtruth=None):
        """Write covariance.npz, timing, ground truth and run.json, and put the folder in place.

        ``info`` a RunInfo; ``timing`` a dict; ``groundtruth`` as in ``finish_run_folder`` (NavStates, a
        Trajectory, or the path of a states CSV copied as is). A run without frames writes no states, trajectory
        or covariance (allowed only for a run that did not complete)."""
        check_run_status(info, self.frames > 0)
        for f in self._files:
            f.flush()
        if self.frames:
            self._write_covariance_npz()
        for f in self._files:
            f.close()
        self._files = []
        for raw in (COVARIANCE_FILE + ".covariance", COVARIANCE_FILE + ".t"):
            (self._tx.path / raw).unlink()
        if not self.frames:
            for name in (STATES_FILE, TRAJECTORY_FILE):
                (self._tx.path / name).unlink()
        finish_run_folder(self._tx.path, info, self.chart if self.frames else None, timing, groundtruth)
        self._tx.commit()

    def _write_covariance_npz(self):
        """covariance.npz as np.savez writes it (stored members covariance.npy then t.npy), streamed from the
        raw files so the (N, 15, 15) array is never in memory."""
        for f in (self._covariance, self._times):
            f.flush()
        members = (("covariance", self._covariance, "<f8", (self.frames, 15, 15)),
                   ("t", self._times, "<i8", (self.frames,)))  # fmt: skip
        with atomic_write(self._tx.path / COVARIANCE_FILE, "wb") as out:
            with zipfile.ZipFile(out, mode="w", compression=zipfile.ZIP_STORED, allowZip64=True) as zf:
                for name, raw, descr, shape in members:
                    header = {"descr": descr, "fortran_order": False, "shape": shape}
                    with zf.open(f"{name}.npy", "w", force_zip64=True) as member, \
                            open(self._path_of(raw), "rb") as src:  # fmt: skip
                        np.lib.format.write_array_header_1_0(member, header)
                        shutil.copyfileobj(src, member, COPY_CHUNK_BYTES)
