"""Lie groups SO(3), SE(3), SE_2(3) (C++ ``cpp/slamlens/lie``).

Tangent vectors are rotation first: SE(3) ``(phi, rho)``, SE_2(3) ``(dtheta, dv, dp)``.
Quaternions are Hamilton ``(w, x, y, z)``; ``jpl_*`` helpers exist for P1's formulas only.
"""

import numpy as np

from slamlens import _core
from slamlens._wrap import export_all

__all__ = [
    "so3_hat", "so3_vee", "so3_exp", "so3_log",
    "so3_left_jacobian", "so3_right_jacobian", "so3_left_jacobian_inv", "so3_right_jacobian_inv",
    "se3_hat", "se3_vee", "se3_exp", "se3_log", "se3_inverse", "se3_adjoint", "se3_act",
    "se3_left_jacobian", "se3_right_jacobian", "se3_left_jacobian_inv", "se3_right_jacobian_inv",
    "se23_hat", "se23_vee", "se23_exp", "se23_log", "se23_inverse", "se23_adjoint",
    "se23_left_jacobian", "se23_right_jacobian", "se23_left_jacobian_inv", "se23_right_jacobian_inv",
    "quat_to_rot", "rot_to_quat", "jpl_quat_to_rot", "rot_to_jpl_quat",
]  # fmt: skip

export_all(_core.lie, __all__, globals())
__all__ += ["rotations_from_quaternions", "quaternions_from_rotations", "rotation_logs", "rotation_angles"]


# Whole trajectories at once: (N, ...) arrays, one C++ call per pose.


def rotations_from_quaternions(q_wxyz):
    """(N, 4) Hamilton quaternions (w, x, y, z) -> (N, 3, 3) rotation matrices."""
    q = np.asarray(q_wxyz, dtype=float).reshape(-1, 4)
    return np.array([quat_to_rot(qk) for qk in q]).reshape(-1, 3, 3)  # noqa: F821 (export_all defines it)


def quaternions_from_rotations(R):
    """(N, 3, 3) rotation matrices -> (N, 4) Hamilton quaternions (w, x, y, z) with w >= 0."""
    R = np.asarray(R, dtype=float).reshape(-1, 3, 3)
    return np.array([rot_to_quat(Rk) for Rk in R]).reshape(-1, 4)  # noqa: F821


def rotation_logs(R):
    """(N, 3, 3) rotations -> (N, 3) rotation vectors Log(R_k), angles in [0, pi]."""
    R = np.asarray(R, dtype=float).reshape(-1, 3, 3)
    return np.array([so3_log(Rk) for Rk in R]).reshape(-1, 3)  # noqa: F821


def rotation_angles(R):
    """(N, 3, 3) rotations -> (N,) rotation angles |Log(R_k)| in radians."""
    return np.linalg.norm(rotation_logs(R), axis=1)
