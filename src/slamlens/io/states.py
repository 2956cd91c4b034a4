"""Navigation-state series and their CSV file: the ASL ``state_groundtruth_estimate0`` layout (17 columns)

``t_ns, p(3), q(w,x,y,z), v(3), b_g(3), b_a(3)`` — int64 nanoseconds, comma-separated, ``#`` header. One type
(:class:`NavStates`) and one reader/writer serve the stream's ``groundtruth_states.csv``, a run's ``states.csv``
and ``groundtruth_states.csv``, and EuRoC's own ground-truth files (``asl=True``). TUM files carry poses only;
positions CSVs (``t_ns, p(3)``, EuRoC's ``leica0/data.csv`` layout) positions only; :func:`read_groundtruth`
tells them apart by their first data row.
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slamlens.io.atomic import atomic_write
from slamlens.io.csv_table import columns, read_table, time_table_spec, write_table
from slamlens.io.errors import InputFileError
from slamlens.io.text import open_input
from slamlens.io.tum import Trajectory, read_tum, write_tum

STATE_COLUMNS = tuple(columns("t_ns:int,px,py,pz,qw,qx,qy,qz,vx,vy,vz,bgx,bgy,bgz,bax,bay,baz"))
# 15 significant digits: better than 1e-9 absolute (the stream's ground truth needs nanometres and nano-units)
# for any |value| < 1e6.
STATE_FORMATS = ["%d"] + ["%.15g"] * 16
# ASL pose files (TUM-VI's mocap0/data.csv, an EuRoC-format trajectory): t_ns, p(3), q(w,x,y,z).
POSE_COLUMNS = STATE_COLUMNS[:8]
# ASL position CSVs (EuRoC's leica0/data.csv, a bag's /leica/position): t_ns, p(3).
POSITION_COLUMNS = STATE_COLUMNS[:4]
_WIDTHS = (("p", 3), ("q_wxyz", 4), ("v", 3), ("b_g", 3), ("b_a", 3))


@dataclass
class NavStates:
    """States T_WB (body = IMU) at increasing ``t_ns`` (N,) int64 ns: position ``p``, Hamilton quaternion
    ``q_wxyz`` of R_WB, velocity ``v``, gyro bias ``b_g``, accelerometer bias ``b_a``; the last three are None
    when unknown (poses-only ground truth), and ``q_wxyz`` too for a positions-only ground truth (EuRoC's
    Leica)."""

    t_ns: np.ndarray
    p: np.ndarray
    q_wxyz: np.ndarray
    v: np.ndarray = None
    b_g: np.ndarray = None
    b_a: np.ndarray = None

    def __len__(self):
        return self.t_ns.size

    @property
    def t(self):
        """Timestamps in seconds (float) on the same clock."""
        return self.t_ns.astype(np.float64) * 1e-9

    @property
    def has_velocity(self):
        return self.v is not None

    @property
    def has_orientation(self):
        return self.q_wxyz is not None

    @property
    def is_full(self):
        """True when velocity and both biases are known (what a states CSV holds)."""
        return self.v is not None and self.b_g is not None and self.b_a is not None

    def trajectory(self, t0_ns=0):
        """The poses as a TUM Trajectory (copies) with times in seconds relative to ``t0_ns``."""
        q = None if self.q_wxyz is None else self.q_wxyz.copy()
        return Trajectory(t=(self.t_ns - t0_ns) * 1e-9, p=self.p.copy(), q_wxyz=q)

    def select(self, mask_or_index):
        """The states at ``mask_or_index`` (unknown parts stay None)."""
        pick = lambda a: None if a is None else a[mask_or_index]  # noqa: E731
        return NavStates(self.t_ns[mask_or_index], self.p[mask_or_index], pick(self.q_wxyz), pick(self.v),
                         pick(self.b_g), pick(self.b_a))  # fmt: skip

    def validate(self, where="state series"):
        """ValueError naming the first problem: shapes, non-finite values, non-increasing times, non-unit
        quaternions (unknown parts, None, are skipped)."""
        n = self.t_ns.size
        for name, width in _WIDTHS:
            value = getattr(self, name)
            if value is None:
                continue
            if value.shape != (n, width):
                raise ValueError(f"{where}: '{name}' has shape {value.shape}, expected ({n}, {width})")
            if not np.all(np.isfinite(value)):
                raise ValueError(f"{where}: '{name}' holds NaN or infinite values")
        not_increasing = np.diff(self.t_ns) <= 0
        if np.any(not_increasing):
            raise ValueError(f"{where}: timestamps do not increase at index {int(np.argmax(not_increasing)) + 1}")
        if self.q_wxyz is None:
            return
        off_unit = np.abs(np.linalg.norm(self.q_wxyz, axis=1) - 1.0) > 1e-6
        if np.any(off_unit):
            raise ValueError(f"{where}: quaternion {int(np.argmax(off_unit))} is not unit")


def seconds_to_ns(t, t0_ns=0):
    """Times in seconds relative to ``t0_ns`` -> int64 nanoseconds on the file clock (rounded to 1 ns)."""
    return np.int64(t0_ns) + np.round(np.asarray(t, dtype=np.float64) * 1e9).astype(np.int64)


def _check_quaternions(path, q, lines):
    norm = np.linalg.norm(q, axis=1)
    bad = np.abs(norm - 1.0) > 1e-3
    if bad.any():
        k = int(np.argmax(bad))
        raise InputFileError(path, f"quaternion norm is {norm[k]:.6f}, expected 1", line=int(lines[k]))
    return q / norm[:, None]


def read_states_csv(path, asl=False):
    """Read a states CSV; InputFileError names file and line of any malformed row (field count, number, NaN,
    non-increasing time, quaternion norm off by more than 1e-3). Quaternions are normalized.

    ``asl=False``: a file slamlens wrote (header names checked, final newline required); ``asl=True``: EuRoC's
    ASL files (any 17 header names, any final newline)."""
    t = read_table(path, time_table_spec(STATE_COLUMNS, external=asl))
    if t["t_ns"].size == 0:
        raise InputFileError(path, "no states in file")
    stack = lambda *names: np.column_stack([t[n] for n in names])  # noqa: E731
    return NavStates(
        t_ns=t["t_ns"],
        p=stack("px", "py", "pz"),
        q_wxyz=_check_quaternions(path, stack("qw", "qx", "qy", "qz"), lines=t["_line"]),
        v=stack("vx", "vy", "vz"),
        b_g=stack("bgx", "bgy", "bgz"),
        b_a=stack("bax", "bay", "baz"),
    )


def read_pose_csv(path):
    """Read an ASL pose CSV (``t_ns, p(3), q_wxyz``; any header names): NavStates with poses only."""
    t = read_table(path, time_table_spec(POSE_COLUMNS, external=True))
    if t["t_ns"].size == 0:
        raise InputFileError(path, "no poses in file")
    stack = lambda *names: np.column_stack([t[n] for n in names])  # noqa: E731
    return NavStates(t_ns=t["t_ns"], p=stack("px", "py", "pz"),
                     q_wxyz=_check_quaternions(path, stack("qw", "qx", "qy", "qz"), lines=t["_line"]))  # fmt: skip


def read_position_csv(path):
    """Read an ASL position CSV (``t_ns, p(3)``; any header names): NavStates with positions only."""
    t = read_table(path, time_table_spec(POSITION_COLUMNS, external=True))
    if t["t_ns"].size == 0:
        raise InputFileError(path, "no positions in file")
    return NavStates(t_ns=t["t_ns"], p=np.column_stack([t["px"], t["py"], t["pz"]]), q_wxyz=None)


def write_position_csv(path, states):
    """Write the positions of NavStates or a Trajectory (absolute seconds) as an ASL position CSV."""
    t_ns = states.t_ns if isinstance(states, NavStates) else seconds_to_ns(states.t)
    NavStates(t_ns=t_ns, p=states.p, q_wxyz=None).validate(str(path))
    with atomic_write(path) as f:
        write_table(f, [c.name for c in POSITION_COLUMNS], [t_ns, *states.p.T], STATE_FORMATS[:4])


def write_states_csv(path, states):
    """Write full states (velocity and biases required) atomically, after :meth:`NavStates.validate`."""
    if not states.is_full:
        raise ValueError(f"{path}: a states CSV needs velocity and biases")
    states.validate(str(path))
    arrays = [states.t_ns, *states.p.T, *states.q_wxyz.T, *states.v.T, *states.b_g.T, *states.b_a.T]
    with atomic_write(path) as f:
        write_table(f, [c.name for c in STATE_COLUMNS], arrays, STATE_FORMATS)


def states_from_trajectory(trajectory):
    """NavStates (poses only) from a TUM trajectory whose ``t`` is absolute seconds."""
    return NavStates(t_ns=seconds_to_ns(trajectory.t), p=trajectory.p, q_wxyz=trajectory.q_wxyz)


def write_groundtruth_tum(path, states, header="timestamp tx ty tz qx qy qz qw (T_WB, body = IMU)"):
    """Write poses as TUM with absolute timestamps in seconds (what evo expects)."""
    write_tum(path, states.trajectory(), header=header)


def _first_row(path):
    with open_input(path) as f:
        return next((line for line in f if line.strip() and not line.startswith("#")), "")


def read_asl_csv(path):
    """An ASL CSV: position rows (4 fields, :func:`read_position_csv`), pose rows (8 fields,
    :func:`read_pose_csv`) or state rows (17 fields, :func:`read_states_csv`; any other count is reported
    against the 17)."""
    fields = len(_first_row(path).split(","))
    if fields == len(POSITION_COLUMNS):
        return read_position_csv(path)
    if fields == len(POSE_COLUMNS):
        return read_pose_csv(path)
    return read_states_csv(path, asl=True)


def read_groundtruth(path):
    """Read a TUM trajectory, an ASL states, pose or position CSV, deciding by the first data row's fields."""
    path = Path(path)
    first = _first_row(path)
    if "," in first and len(first.split(",")) in (len(STATE_COLUMNS), len(POSE_COLUMNS), len(POSITION_COLUMNS)):
        return read_asl_csv(path)
    return states_from_trajectory(read_tum(path))
