"""Per-pose rotation helpers over whole trajectories, built on ``slamlens.lie`` (one C++ call per pose)."""

import numpy as np

from slamlens import lie


def rotations_from_quaternions(q_wxyz):
    """(N, 4) Hamilton quaternions (w, x, y, z) -> (N, 3, 3) rotation matrices."""
    q = np.asarray(q_wxyz, dtype=float).reshape(-1, 4)
    return np.array([lie.quat_to_rot(qk) for qk in q]).reshape(-1, 3, 3)


def quaternions_from_rotations(R):
    """(N, 3, 3) rotation matrices -> (N, 4) Hamilton quaternions (w, x, y, z) with w >= 0."""
    R = np.asarray(R, dtype=float).reshape(-1, 3, 3)
    return np.array([lie.rot_to_quat(Rk) for Rk in R]).reshape(-1, 4)


def rotation_logs(R):
    """(N, 3, 3) rotations -> (N, 3) rotation vectors Log(R_k), angles in [0, pi]."""
    R = np.asarray(R, dtype=float).reshape(-1, 3, 3)
    return np.array([lie.so3_log(Rk) for Rk in R]).reshape(-1, 3)


def rotation_angles(R):
    """(N, 3, 3) rotations -> (N,) rotation angles |Log(R_k)| in radians."""
    return np.linalg.norm(rotation_logs(R), axis=1)
