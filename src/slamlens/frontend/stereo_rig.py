"""The calibrated stereo rig: undistortion to normalized rays, the epipolar test, and stereo triangulation.

Everything here works on rays ``(x, y, 1)`` from :meth:`slamlens.models.Camera.unproject`, so the lens
distortion is removed before any geometry. The epipolar constraint is ``x1^T E x0 = 0`` with the essential
matrix ``E = [t]_x R`` of ``T_C1C0 = T_BC1^-1 T_BC0`` (Hartley & Zisserman, eq. 9.12); its residual is the
distance of each ray from the other's epipolar line on the normalized plane, scaled by the focal length so that
thresholds are in (undistorted) pixels.

Triangulation is the two-ray midpoint in numpy. NOTE: a C++ triangulation is being added to the ``models``
layer; when it lands, :meth:`StereoRig.triangulate` can call it instead (same inputs: two rays and T_C1C0).
"""

from dataclasses import dataclass

import numpy as np

from slamlens.io.calibration import CameraCalibration


def skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


@dataclass
class StereoRig:
    """Left camera C0, right camera C1 and their relative pose ``T_C1C0`` (maps C0 points into C1)."""

    left: CameraCalibration
    right: CameraCalibration

    def __post_init__(self):
        self.camera_left = self.left.camera()
        self.camera_right = self.right.camera()
        self.T_C1C0 = np.linalg.inv(self.right.T_BC) @ self.left.T_BC
        R, t = self.T_C1C0[:3, :3], self.T_C1C0[:3, 3]
        if np.linalg.norm(t) < 1e-6:
            raise ValueError("stereo rig: the two cameras coincide (zero baseline in T_BS), cannot triangulate")
        self.essential = skew(t) @ R
        # Pixels per unit of normalized image plane, for pixel-equivalent thresholds.
        self.focal_left = float(np.mean(self.left.intrinsics[:2]))
        self.focal_right = float(np.mean(self.right.intrinsics[:2]))

    @property
    def baseline(self):
        return float(np.linalg.norm(self.T_C1C0[:3, 3]))

    def rays_left(self, uv):
        return _rays(self.camera_left, uv)

    def rays_right(self, uv):
        return _rays(self.camera_right, uv)

    def epipolar_error_px(self, rays0, rays1):
        """Per pair, the larger of the two point-to-epipolar-line distances, in pixel-equivalent units.

        ``rays0`` (N x 3) in C0, ``rays1`` (N x 3) in C1, both with z = 1. Residual ``e = x1^T E x0``; the line
        of x0 in image 1 is ``l1 = E x0``, so the distance there is ``|e| / ||l1[:2]||`` (and ``E^T x1`` in 0).
        """
        rays0 = np.asarray(rays0, dtype=float).reshape(-1, 3)
        rays1 = np.asarray(rays1, dtype=float).reshape(-1, 3)
        l1 = rays0 @ self.essential.T
        l0 = rays1 @ self.essential
        e = np.abs(np.sum(rays1 * l1, axis=1))
        with np.errstate(divide="ignore", invalid="ignore"):
            d1 = e / np.linalg.norm(l1[:, :2], axis=1) * self.focal_right
            d0 = e / np.linalg.norm(l0[:, :2], axis=1) * self.focal_left
        return np.nan_to_num(np.maximum(d0, d1), nan=np.inf)

    def epipolar_error_matrix_px(self, rays0, rays1):
        """All pairs: entry (i, j) is :meth:`epipolar_error_px` of left ray i and right ray j."""
        l1 = rays0 @ self.essential.T  # N0 x 3 lines in image 1
        l0 = rays1 @ self.essential  # N1 x 3 lines in image 0
        e = np.abs(l1 @ rays1.T)  # x1_j^T E x0_i
        with np.errstate(divide="ignore", invalid="ignore"):
            d1 = e / np.linalg.norm(l1[:, :2], axis=1)[:, None] * self.focal_right
            d0 = e / np.linalg.norm(l0[:, :2], axis=1)[None, :] * self.focal_left
        return np.nan_to_num(np.maximum(d0, d1), nan=np.inf)

    def triangulate(self, rays0, rays1):
        """Midpoint of the closest points of the two rays, in C0: ``(N x 3 points, N depths in C0, N depths in C1)``.

        Solves ``s0 x0 - s1 (R^T x1) = -R^T t`` (the C1 centre in C0 is ``-R^T t``) in least squares per pair;
        depths are the ``z`` of the point in each camera (non-positive means behind, parallel rays give inf).
        """
        rays0 = np.asarray(rays0, dtype=float).reshape(-1, 3)
        rays1 = np.asarray(rays1, dtype=float).reshape(-1, 3)
        R, t = self.T_C1C0[:3, :3], self.T_C1C0[:3, 3]
        c1 = -R.T @ t
        d0 = rays0
        d1 = rays1 @ R  # rows: R^T x1
        a = np.sum(d0 * d0, axis=1)
        b = np.sum(d0 * d1, axis=1)
        c = np.sum(d1 * d1, axis=1)
        det = a * c - b * b
        r0, r1 = d0 @ c1, d1 @ c1
        with np.errstate(divide="ignore", invalid="ignore"):
            s0 = (c * r0 - b * r1) / det
            s1 = (b * r0 - a * r1) / det
        p0 = s0[:, None] * d0
        p1 = c1 + s1[:, None] * d1
        points = 0.5 * (p0 + p1)
        points_C1 = points @ R.T + t
        return points, points[:, 2], points_C1[:, 2]


def _rays(camera, uv):
    """Rays of pixels; pixels whose undistortion fails (outside the invertible region) get NaN rays."""
    uv = np.asarray(uv, dtype=float).reshape(-1, 2)
    if uv.shape[0] == 0:
        return np.empty((0, 3))
    try:
        return camera.unproject(uv)
    except RuntimeError:
        rays = np.full((uv.shape[0], 3), np.nan)
        for i, p in enumerate(uv):
            try:
                rays[i] = camera.unproject(p[None])[0]
            except RuntimeError:
                pass
        return rays
