"""Writing a run folder frame by frame, so a long run's memory stays flat (issue 9, part 4).

:class:`RunFolderWriter` appends each frame's state to hidden temporary ``states.csv`` and ``trajectory.txt``
files and its 15x15 covariance and time stamp to temporary raw binary files; :meth:`RunFolderWriter.finish`
streams the raw covariances into ``covariance.npz`` (the .npy header, then the bytes in chunks) and renames every
file into place, ``run.json`` last. The folder it writes is the one ``write_run_output`` writes from whole arrays
(same files, same text, same arrays); an exception or interruption before ``finish`` removes the temporary files
and leaves the folder as it was (an earlier run's files, complete, or nothing).
"""

import shutil
import zipfile
from pathlib import Path

import numpy as np

from slamlens.eval.run_output import (COVARIANCE_FILE, INFO_FILE, STATES_FILE, STATUSES, TRAJECTORY_FILE,
                                      CovarianceSeries, finish_run_folder)  # fmt: skip
from slamlens.io.atomic import atomic_write, commit_temporary, discard_temporary, open_temporary
from slamlens.io.csv_table import append_rows, write_table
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
        self._temps = []
        self.run_dir.mkdir(parents=True, exist_ok=True)
        try:
            self._states = self._open(STATES_FILE, "w")
            self._trajectory = self._open(TRAJECTORY_FILE, "w")
            self._covariance = self._open(COVARIANCE_FILE + ".covariance", "wb")
            self._times = self._open(COVARIANCE_FILE + ".t", "wb")
        except BaseException:
            self.abort()
            raise
        self._write_headers()

    def _open(self, name, mode):
        f, tmp = open_temporary(self.run_dir / name, mode)
        self._temps.append((f, tmp))
        return f

    def _path_of(self, f):
        return next(tmp for g, tmp in self._temps if g is f)

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        self.abort()  # after finish() there is nothing left to remove
        return False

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
        """Put the files in place (states, trajectory, covariance, timing, ground truth, run.json last).

        ``info`` a RunInfo; ``timing`` a dict; ``groundtruth`` as in ``finish_run_folder`` (NavStates, a
        Trajectory, or the path of a states CSV copied as is). A run without frames writes no states, trajectory
        or covariance (allowed only for a failed run)."""
        if info.status not in STATUSES:
            raise ValueError(f"run status '{info.status}' is not one of {', '.join(STATUSES)}")
        if self.frames == 0 and info.status == "ok":
            raise ValueError("a successful run must have states")
        # Until now the folder held the previous run, if any, complete; from here it is incomplete until run.json.
        (self.run_dir / INFO_FILE).unlink(missing_ok=True)
        written = set()
        if self.frames:
            commit_temporary(self._states, self._path_of(self._states), self.run_dir / STATES_FILE)
            commit_temporary(self._trajectory, self._path_of(self._trajectory), self.run_dir / TRAJECTORY_FILE)
            self._write_covariance_npz()
            written = {STATES_FILE, TRAJECTORY_FILE, COVARIANCE_FILE}
        self.abort()
        finish_run_folder(self.run_dir, info, written, self.chart if self.frames else None, timing, groundtruth)

    def _write_covariance_npz(self):
        """covariance.npz as np.savez writes it (stored members covariance.npy then t.npy), streamed from the
        raw files so the (N, 15, 15) array is never in memory."""
        for f in (self._covariance, self._times):
            f.flush()
        members = (("covariance", self._covariance, "<f8", (self.frames, 15, 15)),
                   ("t", self._times, "<i8", (self.frames,)))  # fmt: skip
        with atomic_write(self.run_dir / COVARIANCE_FILE, "wb") as out:
            with zipfile.ZipFile(out, mode="w", compression=zipfile.ZIP_STORED, allowZip64=True) as zf:
                for name, raw, descr, shape in members:
                    header = {"descr": descr, "fortran_order": False, "shape": shape}
                    with zf.open(f"{name}.npy", "w", force_zip64=True) as member, \
                            open(self._path_of(raw), "rb") as src:  # fmt: skip
                        np.lib.format.write_array_header_1_0(member, header)
                        shutil.copyfileobj(src, member, COPY_CHUNK_BYTES)

    def abort(self):
        """Remove the temporary files (those not yet renamed into place)."""
        for f, tmp in self._temps:
            discard_temporary(f, tmp)
        self._temps = []
