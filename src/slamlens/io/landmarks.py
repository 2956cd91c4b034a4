"""Landmark position files, ``#landmark,x,y,z`` (world frame, metres): a simulated stream's true landmarks and a
run's recorded ones (``slamlens run --record-landmarks``)."""

import numpy as np

from slamlens.io.atomic import atomic_write
from slamlens.io.csv_table import TableSpec, columns, read_table, write_table

LANDMARK_SPEC = TableSpec(tuple(columns("landmark:int,x,y,z")), order=(("landmark", "strict"),))


def read_landmarks_csv(path):
    """``(ids (M,), xyz (M, 3))``; InputFileError names the file and line of a bad row."""
    t = read_table(path, LANDMARK_SPEC)
    return t["landmark"], np.column_stack([t["x"], t["y"], t["z"]])


def write_landmarks_csv(path, ids, xyz):
    xyz = np.asarray(xyz, dtype=float).reshape(-1, 3)
    with atomic_write(path) as f:
        write_table(f, ["landmark", "x", "y", "z"], [np.asarray(ids, np.int64), *xyz.T], ["%d"] + ["%.9f"] * 3)
