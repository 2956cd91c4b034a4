"""Trajectories in the formats other tools read (evo's ``tum``, ``euroc`` and ``kitti`` commands):

- ``tum``:   ``timestamp[s] tx ty tz qx qy qz qw`` (slamlens' own, :mod:`slamlens.io.tum`);
- ``euroc``: the ASL pose CSV of EuRoC's ground truth, ``#timestamp [ns],p_RS_R_x [m],...,q_RS_w [],...``
             (the first 8 columns of ``state_groundtruth_estimate0/data.csv``);
- ``kitti``: one row-major 3x4 matrix ``[R | p]`` per line (no times: KITTI odometry keeps them apart, so a
             ``<stem>_times.txt`` of seconds, one per line, is written beside it).
"""

from pathlib import Path

import numpy as np

from slamlens import lie
from slamlens.io.atomic import atomic_write
from slamlens.io.states import seconds_to_ns
from slamlens.io.tum import write_tum

FORMATS = ("tum", "euroc", "kitti")
EUROC_HEADER = ("#timestamp [ns],p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],"
                "q_RS_z []")  # fmt: skip


def kitti_times_path(path):
    path = Path(path)
    return path.with_name(f"{path.stem}_times.txt")


def write_trajectory(path, trajectory, fmt="tum", header=None):
    """Write a Trajectory (``t`` in absolute seconds) in ``fmt``; returns the files written."""
    if fmt not in FORMATS:
        raise ValueError(f"unknown trajectory format '{fmt}': expected one of {', '.join(FORMATS)}")
    path = Path(path)
    if fmt == "tum":
        write_tum(path, trajectory, header=header)
        return [path]
    if fmt == "euroc":
        t_ns = seconds_to_ns(trajectory.t)
        with atomic_write(path) as f:
            f.write(EUROC_HEADER + "\n")
            for k in range(t_ns.size):
                values = ",".join(f"{x:.9f}" for x in (*trajectory.p[k], *trajectory.q_wxyz[k]))
                f.write(f"{int(t_ns[k])},{values}\n")
        return [path]
    with atomic_write(path) as f:
        for p, q in zip(trajectory.p, trajectory.q_wxyz):
            matrix = np.column_stack([lie.quat_to_rot(q), p])
            f.write(" ".join(f"{x:.9e}" for x in matrix.reshape(-1)) + "\n")
    times = kitti_times_path(path)
    with atomic_write(times) as f:
        f.writelines(f"{t:.9f}\n" for t in trajectory.t)
    return [path, times]
