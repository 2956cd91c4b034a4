"""TUM trajectory files, read and written as evo does: ``timestamp tx ty tz qx qy qz qw`` per line.

Lines starting with ``#`` and blank lines are skipped; separators are spaces or commas; extra columns after
the eighth are ignored (the OpenVINS ``udel_gore.txt`` carries six). Timestamps are seconds (float).
Quaternions are returned Hamilton ``(w, x, y, z)``, slamlens' internal order (DESIGN.md Sec. 3).
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slamlens.io.atomic import atomic_write
from slamlens.io.errors import InputFileError
from slamlens.io.text import read_input_text


@dataclass
class Trajectory:
    """Poses T_WB at timestamps: ``t`` (N,) seconds, ``p`` (N, 3), ``q_wxyz`` (N, 4) unit quaternions, or None
    for positions only (a ground truth such as EuRoC's Leica: no orientation)."""

    t: np.ndarray
    p: np.ndarray
    q_wxyz: np.ndarray

    def __len__(self):
        return self.t.size

    @property
    def has_orientation(self):
        return self.q_wxyz is not None


def read_tum(path):
    """Read a TUM trajectory; raises InputFileError naming the line for any malformed row."""
    path = Path(path)
    rows = []
    lines = read_input_text(path).splitlines()
    for number, line in enumerate(lines, start=1):
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        fields = text.replace(",", " ").split()
        if len(fields) < 8:
            raise InputFileError(path, f"expected 8 columns 'timestamp tx ty tz qx qy qz qw', got {len(fields)}",
                                 line=number)  # fmt: skip
        try:
            values = [float(f) for f in fields[:8]]
        except ValueError as exc:
            raise InputFileError(path, f"not a number: {exc}", line=number) from exc
        if not np.all(np.isfinite(values)):
            raise InputFileError(path, "NaN or infinite value", line=number)
        norm = np.linalg.norm(values[4:8])
        if abs(norm - 1.0) > 1e-3:
            raise InputFileError(path, f"quaternion norm is {norm:.6f}, expected 1", line=number)
        if rows and values[0] <= rows[-1][1][0]:
            raise InputFileError(path, f"timestamp {fields[0]} does not increase (previous {rows[-1][1][0]!r})",
                                 line=number)  # fmt: skip
        rows.append((number, values))
    if not rows:
        raise InputFileError(path, "no poses in file")
    data = np.array([v for _, v in rows])
    q_xyzw = data[:, 4:8] / np.linalg.norm(data[:, 4:8], axis=1, keepdims=True)
    return Trajectory(t=data[:, 0], p=data[:, 1:4], q_wxyz=q_xyzw[:, [3, 0, 1, 2]])


def tum_line(t, p, q_wxyz):
    """One TUM row ``t tx ty tz qx qy qz qw`` (9 decimals, newline-terminated) of time ``t`` [s], position and
    Hamilton quaternion (w, x, y, z)."""
    w, x, y, z = q_wxyz
    return f"{t:.9f} {p[0]:.9f} {p[1]:.9f} {p[2]:.9f} {x:.9f} {y:.9f} {z:.9f} {w:.9f}\n"


def write_tum(path, trajectory, header=None):
    """Write a trajectory in TUM format, atomically; timestamps with nanosecond resolution."""
    t, p, q = trajectory.t, trajectory.p, trajectory.q_wxyz
    if not (t.shape[0] == p.shape[0] == q.shape[0]):
        raise ValueError("trajectory arrays differ in length")
    with atomic_write(path) as f:
        if header:
            f.write(f"# {header}\n")
        for k in range(t.shape[0]):
            f.write(tum_line(t[k], p[k], q[k]))
