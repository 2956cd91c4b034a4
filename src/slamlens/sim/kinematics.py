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
        return lie.quaternions_from_rotations(self.R)


def ideal_imu(kin, gravity):
    """Noise-free gyroscope and accelerometer samples (N, 3) each."""
    specific_force_W = kin.a - np.asarray(gravity, dtype=float)
    return kin.omega.copy(), np.einsum("nji,nj->ni", kin.R, specific_force_W)
