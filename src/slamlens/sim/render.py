"""Which landmarks a camera sees at a pose, and their exact pixels.

A point is visible when it lies in front of the camera between ``min_depth`` and ``max_depth``, inside the
camera's field of view in normalized coordinates (the undistorted image corners plus a margin: this keeps
radial-tangential distortion, whose polynomial folds back far outside the image, from mapping points behind
the field of view into the image), and its projection lands inside the image with ``border`` pixels to spare.
Projection is the C++ camera model, ``Camera.project`` on an N x 3 batch.
"""

import numpy as np


class CameraView:
    """A calibrated camera on the body: projects world points seen from body poses T_WB."""

    def __init__(self, calibration, min_depth=0.2, max_depth=30.0, border=2.0):
        self.calibration = calibration
        self.model = calibration.camera()
        self.R_BC = calibration.T_BC[:3, :3]
        self.p_BC = calibration.T_BC[:3, 3]
        self.min_depth, self.max_depth, self.border = min_depth, max_depth, border
        w, h = calibration.width, calibration.height
        corners = np.array([[0, 0], [w - 1, 0], [0, h - 1], [w - 1, h - 1], [w / 2, 0], [w / 2, h - 1],
                            [0, h / 2], [w - 1, h / 2]], dtype=float)  # fmt: skip
        # A fisheye's image corners can lie beyond 90 degrees, where no (x, y, 1) ray exists: those are left out.
        rays = np.array([ray for ray in map(self._ray, corners) if ray is not None])
        self.fov_x = 1.05 * np.abs(rays[:, 0]).max()
        self.fov_y = 1.05 * np.abs(rays[:, 1]).max()

    def _ray(self, uv):
        try:
            return self.model.unproject(uv[None])[0]
        except RuntimeError:
            return None

    def points_in_camera(self, R_WB, p_WB, points_W):
        """Points in the camera frame: p_C = R_BC^T (R_WB^T (p_W - p_WB) - p_BC)."""
        p_B = (points_W - p_WB) @ R_WB
        return (p_B - self.p_BC) @ self.R_BC

    def project(self, R_WB, p_WB, points_W):
        """Pixels (M, 2), NaN where not visible, and the visibility mask (M,)."""
        p_C = self.points_in_camera(R_WB, p_WB, points_W)
        z = p_C[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            x, y = p_C[:, 0] / z, p_C[:, 1] / z
        ok = (z > self.min_depth) & (z < self.max_depth) & (np.abs(x) < self.fov_x) & (np.abs(y) < self.fov_y)
        uv = np.full((points_W.shape[0], 2), np.nan)
        if ok.any():
            pix, valid = self.model.project(np.ascontiguousarray(p_C[ok]))
            inside = valid & self._inside(pix)
            sub = np.flatnonzero(ok)
            ok[sub[~inside]] = False
            uv[sub[inside]] = pix[inside]
        return uv, ok

    def _inside(self, uv):
        b = self.border
        w, h = self.calibration.width, self.calibration.height
        return (uv[:, 0] >= b) & (uv[:, 1] >= b) & (uv[:, 0] <= w - 1 - b) & (uv[:, 1] <= h - 1 - b)
