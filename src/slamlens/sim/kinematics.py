"""Body kinematics sampled at times, and the ideal (noise-free) IMU they produce.

The ideal IMU of DESIGN.md Sec. 3 conventions: gyroscope ``omega_m = omega_B`` (body angular velocity), and
accelerometer ``a_m = R_WB^T (a_W - g)`` (specific force, ``g = (0, 0, -9.81)`` in W).
"""

from dataclasses import dataclass

import numpy as np

from slamlens import lie


@dataclass
class Kinematics:
    """``t`` (N,) s; ``R`` (N, 3, 3) R_WB; ``p``, ``v``, ``a`` (N, 3) in W; ``omega`` (N, 3) in B."""

    t: np.ndarray
    R: np.ndarray
    p: np.ndarray
    v: np.ndarray
    a: np.ndarray
    omega: np.ndarray

    def __len__(self):
        return self.t.size

    def quaternions(self):
        """(N, 4) Hamilton (w, x, y, z) quaternions of R."""
        return np.array([lie.rot_to_quat(R) for R in self.R])


def ideal_imu(kin, gravity):
    """Noise-free gyroscope and accelerometer samples (N, 3) each."""
    specific_force_W = kin.a - np.asarray(gravity, dtype=float)
    return kin.omega.copy(), np.einsum("nji,nj->ni", kin.R, specific_force_W)


def rotations_from_quaternions(q_wxyz):
    """(N, 3, 3) rotation matrices of (N, 4) quaternions."""
    return np.array([lie.quat_to_rot(q) for q in np.asarray(q_wxyz, dtype=float)])
