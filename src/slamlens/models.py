"""Sensor models (C++ ``cpp/slamlens/models``): cameras; IMU preintegration and landmarks as they land."""

import numpy as np

from slamlens import _core


class Camera(_core.models.Camera):
    """Pinhole camera; ``Camera(intrinsics=(fx, fy, cx, cy), distortion_model, distortion, width, height)``.

    Accepts any array-like for the vectors; ``project(N x 3)`` returns ``(N x 2 pixels, N valid flags)``.
    """

    def __init__(self, intrinsics, distortion_model, distortion, width, height):
        super().__init__(np.asarray(intrinsics, dtype=float), str(distortion_model),
                         np.asarray(distortion, dtype=float), int(width), int(height))  # fmt: skip

    def project(self, points_C):
        return super().project(np.ascontiguousarray(points_C, dtype=float).reshape(-1, 3))

    def unproject(self, uv):
        return super().unproject(np.ascontiguousarray(uv, dtype=float).reshape(-1, 2))

    def project_jacobian(self, point_C):
        return super().project_jacobian(np.asarray(point_C, dtype=float))
