"""Ground-truth navigation states: ASL ``state_groundtruth_estimate0`` CSV (t, p, q_wxyz, v, b_g, b_a) or TUM.

The stream's ``groundtruth_states.csv`` uses the ASL column order, so one reader serves both. TUM files carry
poses only; :func:`read_groundtruth` tells the two apart by their first data row.
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slamlens.io.atomic import atomic_write
from slamlens.io.csv_table import TableSpec, columns, read_table, write_table
from slamlens.io.errors import InputFileError
from slamlens.io.tum import Trajectory, read_tum, write_tum

STATE_COLUMNS = tuple(columns("t_ns:int,px,py,pz,qw,qx,qy,qz,vx,vy,vz,bgx,bgy,bgz,bax,bay,baz"))
STATE_FORMATS = ["%d"] + ["%.9f"] * 16


@dataclass
class NavStates:
    """True states T_WB (body = IMU) at ``t_ns`` (N,) int64 ns; ``v``, ``b_g``, ``b_a`` are None when unknown."""

    t_ns: np.ndarray
    p: np.ndarray
    q_wxyz: np.ndarray
    v: np.ndarray = None
    b_g: np.ndarray = None
    b_a: np.ndarray = None

    def __len__(self):
        return self.t_ns.size

    @property
    def has_velocity(self):
        return self.v is not None

    def trajectory(self, t0_ns=0):
        """The poses as a TUM Trajectory with times in seconds relative to ``t0_ns``."""
        return Trajectory(t=(self.t_ns - t0_ns) * 1e-9, p=self.p, q_wxyz=self.q_wxyz)

    def select(self, mask_or_index):
        pick = lambda a: None if a is None else a[mask_or_index]  # noqa: E731
        return NavStates(self.t_ns[mask_or_index], self.p[mask_or_index], self.q_wxyz[mask_or_index],
                         pick(self.v), pick(self.b_g), pick(self.b_a))  # fmt: skip


def _check_quaternions(path, q, lines):
    norm = np.linalg.norm(q, axis=1)
    bad = np.abs(norm - 1.0) > 1e-3
    if bad.any():
        k = int(np.argmax(bad))
        raise InputFileError(path, f"quaternion norm is {norm[k]:.6f}, expected 1", line=int(lines[k]))
    return q / norm[:, None]


def read_states_csv(path, asl=False):
    """Read a states table (``asl=True``: EuRoC/ASL header names, checked by count)."""
    spec = TableSpec(STATE_COLUMNS, header="count" if asl else "names", order=(("t_ns", "strict"),),
                     require_newline=not asl)  # fmt: skip
    t = read_table(path, spec)
    stack = lambda *names: np.column_stack([t[n] for n in names])  # noqa: E731
    return NavStates(
        t_ns=t["t_ns"],
        p=stack("px", "py", "pz"),
        q_wxyz=_check_quaternions(path, stack("qw", "qx", "qy", "qz"), lines=t["_line"]),
        v=stack("vx", "vy", "vz"),
        b_g=stack("bgx", "bgy", "bgz"),
        b_a=stack("bax", "bay", "baz"),
    )


def write_states_csv(path, states):
    """Write full states (velocity and biases required) atomically."""
    if states.v is None or states.b_g is None or states.b_a is None:
        raise ValueError("groundtruth_states.csv needs velocity and biases")
    arrays = [states.t_ns, *states.p.T, *states.q_wxyz.T, *states.v.T, *states.b_g.T, *states.b_a.T]
    with atomic_write(path) as f:
        write_table(f, [c.name for c in STATE_COLUMNS], arrays, STATE_FORMATS)


def states_from_trajectory(trajectory):
    """NavStates (poses only) from a TUM trajectory whose ``t`` is absolute seconds."""
    t_ns = np.round(np.asarray(trajectory.t, dtype=np.float64) * 1e9).astype(np.int64)
    return NavStates(t_ns=t_ns, p=trajectory.p, q_wxyz=trajectory.q_wxyz)


def write_groundtruth_tum(path, states, header="timestamp tx ty tz qx qy qz qw (T_WB, body = IMU)"):
    """Write poses as TUM with absolute timestamps in seconds (what evo expects)."""
    write_tum(path, Trajectory(t=states.t_ns * 1e-9, p=states.p, q_wxyz=states.q_wxyz), header=header)


def read_groundtruth(path):
    """Read a TUM trajectory or an ASL states CSV, deciding by the field count of the first data row."""
    path = Path(path)
    try:
        with open(path) as f:
            first = next((line for line in f if line.strip() and not line.startswith("#")), "")
    except OSError as exc:
        raise InputFileError(path, f"cannot read: {exc.strerror}") from exc
    fields = first.replace(",", " ").split()
    if len(fields) == len(STATE_COLUMNS) and "," in first:
        return read_states_csv(path, asl=True)
    return states_from_trajectory(read_tum(path))
