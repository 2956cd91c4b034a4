"""Trajectory alignment: Umeyama's closed-form least squares (P1 ref. [30]) in se3, sim3, posyaw or none.

Every method finds ``(s, R, t)`` minimizing ``sum_k || p_ref_k - (s R p_est_k + t) ||^2`` over its group:

- ``sim3``:   rotation, translation and scale (Umeyama 1991, eqs. 40-42);
- ``se3``:    rotation and translation (the same with s = 1);
- ``posyaw``: translation and a rotation about the gravity axis z only (4 DOF, the unobservable directions of
  visual-inertial odometry), closed form: with centred points a_k (estimate) and b_k (reference), the best yaw is
  ``atan2(sum (a_x b_y - a_y b_x), sum (a_x b_x + a_y b_y))`` because R_z(psi) leaves z unchanged and the cost
  is ``const - 2 (cos psi * C + sin psi * S)``;
- ``none``:   identity.

The aligned estimate is ``p' = s R p + t`` and ``R_WB' = R R_WB``.
"""

from dataclasses import dataclass

import numpy as np

from slamlens.io.tum import Trajectory
from slamlens.lie import quaternions_from_rotations, rotations_from_quaternions

ALIGNMENTS = ("se3", "sim3", "posyaw", "none")


@dataclass
class Alignment:
    """The similarity ``x -> s R x + t`` that maps estimate coordinates into reference coordinates."""

    R: np.ndarray
    t: np.ndarray
    s: float = 1.0
    method: str = "none"

    def apply(self, trajectory):
        """The trajectory with its poses mapped by this alignment (a new Trajectory)."""
        p = self.s * trajectory.p @ self.R.T + self.t
        R_new = np.einsum("ij,njk->nik", self.R, rotations_from_quaternions(trajectory.q_wxyz))
        return Trajectory(t=trajectory.t.copy(), p=p, q_wxyz=quaternions_from_rotations(R_new))

    def matrix(self):
        """4x4 homogeneous matrix [[s R, t], [0, 1]]."""
        T = np.eye(4)
        T[:3, :3] = self.s * self.R
        T[:3, 3] = self.t
        return T


def _check_points(p_est, p_ref, minimum):
    p_est = np.asarray(p_est, dtype=float)
    p_ref = np.asarray(p_ref, dtype=float)
    if p_est.shape != p_ref.shape or p_est.ndim != 2 or p_est.shape[1] != 3:
        raise ValueError(f"alignment needs two (N, 3) point sets of equal size, got {p_est.shape} and {p_ref.shape}")
    if p_est.shape[0] < minimum:
        raise ValueError(f"alignment needs at least {minimum} associated poses, got {p_est.shape[0]}")
    return p_est, p_ref


def umeyama(p_est, p_ref, with_scale):
    """Umeyama (1991): the (s, R, t) with p_ref ~ s R p_est + t in least squares; s = 1 unless with_scale."""
    p_est, p_ref = _check_points(p_est, p_ref, 3)
    mu_est, mu_ref = p_est.mean(axis=0), p_ref.mean(axis=0)
    a, b = p_est - mu_est, p_ref - mu_ref
    sigma = b.T @ a / p_est.shape[0]  # Umeyama eq. 38, cross-covariance
    U, d, Vt = np.linalg.svd(sigma)
    S = np.eye(3)
    if np.linalg.det(U) * np.linalg.det(Vt) < 0:  # eq. 39: reflection -> rotation
        S[2, 2] = -1.0
    if np.sum(d > d[0] * 1e-12) < 2:
        raise ValueError("alignment is degenerate: the associated positions are (nearly) collinear")
    R = U @ S @ Vt  # eq. 40
    s = 1.0
    if with_scale:
        variance_est = np.mean(np.sum(a * a, axis=1))  # eq. 36
        s = float(np.trace(np.diag(d) @ S) / variance_est)  # eq. 42
    t = mu_ref - s * R @ mu_est  # eq. 41
    return s, R, t


def yaw_alignment(p_est, p_ref):
    """Closed-form 4-DOF alignment: rotation about z and translation (see the module docstring)."""
    p_est, p_ref = _check_points(p_est, p_ref, 2)
    mu_est, mu_ref = p_est.mean(axis=0), p_ref.mean(axis=0)
    a, b = p_est - mu_est, p_ref - mu_ref
    cos_term = np.sum(a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1])
    sin_term = np.sum(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
    if np.hypot(cos_term, sin_term) == 0.0:
        raise ValueError("posyaw alignment is degenerate: the associated positions do not move horizontally")
    psi = np.arctan2(sin_term, cos_term)
    c, s = np.cos(psi), np.sin(psi)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return R, mu_ref - R @ mu_est


def align(ref, est, method):
    """The Alignment of ``est`` onto ``ref`` (already associated pose by pose) with the named method."""
    if method == "none":
        return Alignment(R=np.eye(3), t=np.zeros(3), s=1.0, method="none")
    if method in ("se3", "sim3"):
        s, R, t = umeyama(est.p, ref.p, with_scale=method == "sim3")
        return Alignment(R=R, t=t, s=s, method=method)
    if method == "posyaw":
        R, t = yaw_alignment(est.p, ref.p)
        return Alignment(R=R, t=t, s=1.0, method=method)
    raise ValueError(f"unknown alignment '{method}': expected one of {', '.join(ALIGNMENTS)}")
