"""Navigation-state series and their CSV file, the layout of EuRoC's ASL ground-truth ``*_states.csv``:

``timestamp[ns], p(3), q(w,x,y,z), v(3), b_g(3), b_a(3)`` — 17 comma-separated columns per line, ``#`` header.
The same reader therefore loads a run's ``states.csv``, its ``groundtruth_states.csv`` and the shared EuRoC
ground truth files.
"""

from dataclasses import dataclass

import numpy as np

from slamlens.io.atomic import atomic_write
from slamlens.io.errors import InputFileError
from slamlens.io.text import read_input_text
from slamlens.io.tum import Trajectory

STATES_HEADER = "#timestamp[ns],px,py,pz,qw,qx,qy,qz,vx,vy,vz,bgx,bgy,bgz,bax,bay,baz"
_COLUMNS = 17


@dataclass
class StateSeries:
    """Navigation states at increasing times: ``t_ns`` (N,) int64 nanoseconds on the file's clock, position
    ``p``, Hamilton quaternion ``q_wxyz`` of R_WB, velocity ``v``, gyro bias ``b_g``, accelerometer bias ``b_a``."""

    t_ns: np.ndarray
    p: np.ndarray
    q_wxyz: np.ndarray
    v: np.ndarray
    b_g: np.ndarray
    b_a: np.ndarray

    def __len__(self):
        return self.t_ns.size

    @property
    def t(self):
        """Timestamps in seconds (float) on the same clock."""
        return self.t_ns.astype(np.float64) * 1e-9

    def trajectory(self):
        """The pose part as a Trajectory (seconds)."""
        return Trajectory(t=self.t, p=self.p.copy(), q_wxyz=self.q_wxyz.copy())

    def select(self, indices):
        """The states at ``indices``."""
        return StateSeries(*(getattr(self, name)[indices] for name in ("t_ns", "p", "q_wxyz", "v", "b_g", "b_a")))

    def validate(self, where="state series"):
        """ValueError naming the first problem: shapes, non-increasing times, non-finite or non-unit values."""
        n = self.t_ns.size
        for name, width in (("p", 3), ("q_wxyz", 4), ("v", 3), ("b_g", 3), ("b_a", 3)):
            if getattr(self, name).shape != (n, width):
                raise ValueError(f"{where}: '{name}' has shape {getattr(self, name).shape}, expected ({n}, {width})")
            if not np.all(np.isfinite(getattr(self, name))):
                raise ValueError(f"{where}: '{name}' holds NaN or infinite values")
        not_increasing = np.diff(self.t_ns) <= 0
        if np.any(not_increasing):
            raise ValueError(f"{where}: timestamps do not increase at index {int(np.argmax(not_increasing)) + 1}")
        norms = np.linalg.norm(self.q_wxyz, axis=1)
        if np.any(np.abs(norms - 1.0) > 1e-6):
            raise ValueError(f"{where}: quaternion {int(np.argmax(np.abs(norms - 1.0) > 1e-6))} is not unit")


def seconds_to_ns(t, t0_ns=0):
    """Times in seconds relative to ``t0_ns`` -> int64 nanoseconds on the file clock (rounded to 1 ns)."""
    return np.int64(t0_ns) + np.round(np.asarray(t, dtype=np.float64) * 1e9).astype(np.int64)


def write_states_csv(path, states):
    """Write a StateSeries atomically (17 columns, see module docstring)."""
    states.validate(str(path))
    values = np.hstack([states.p, states.q_wxyz, states.v, states.b_g, states.b_a])
    with atomic_write(path) as f:
        f.write(STATES_HEADER + "\n")
        for stamp, row in zip(states.t_ns, values):
            f.write(f"{int(stamp)}," + ",".join(f"{x:.12g}" for x in row) + "\n")


def read_states_csv(path):
    """Read a states CSV; InputFileError names the line of any malformed row. Quaternions are normalized."""
    lines = read_input_text(path).splitlines()
    stamps, rows = [], []
    for number, line in enumerate(lines, start=1):
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        fields = [f.strip() for f in text.split(",")]
        if len(fields) != _COLUMNS:
            raise InputFileError(path, f"expected {_COLUMNS} columns 'timestamp[ns], p(3), q(w,x,y,z), v(3), "
                                       f"b_g(3), b_a(3)', got {len(fields)}", line=number)  # fmt: skip
        try:
            stamp = int(fields[0])
            values = [float(f) for f in fields[1:]]
        except ValueError as exc:
            raise InputFileError(path, f"not a number (timestamp must be integer nanoseconds): {exc}", line=number)
        if not np.all(np.isfinite(values)):
            raise InputFileError(path, "NaN or infinite value", line=number)
        if abs(np.linalg.norm(values[3:7]) - 1.0) > 1e-3:
            raise InputFileError(path, f"quaternion norm is {np.linalg.norm(values[3:7]):.6f}, expected 1", line=number)
        if stamps and stamp <= stamps[-1]:
            raise InputFileError(path, f"timestamp {stamp} does not increase (previous {stamps[-1]})", line=number)
        stamps.append(stamp)
        rows.append(values)
    if not rows:
        raise InputFileError(path, "no states in file")
    data = np.array(rows)
    q = data[:, 3:7] / np.linalg.norm(data[:, 3:7], axis=1, keepdims=True)
    return StateSeries(t_ns=np.array(stamps, dtype=np.int64), p=data[:, 0:3], q_wxyz=q, v=data[:, 7:10],
                       b_g=data[:, 10:13], b_a=data[:, 13:16])  # fmt: skip
