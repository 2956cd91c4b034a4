"""The stereo acceptance test shared by both trackers: epipolar residual, then depth in front of both cameras."""

from dataclasses import dataclass

import numpy as np


@dataclass
class StereoCheck:
    """Per candidate pair: ``accepted`` mask, ``epipolar_px`` residual, ``points_C0`` triangulated (N x 3)."""

    accepted: np.ndarray
    epipolar_inlier: np.ndarray
    epipolar_px: np.ndarray
    points_C0: np.ndarray


def check_stereo_pairs(rig, uv_left, uv_right, settings):
    """Accept a left/right pixel pair when its epipolar residual is below ``settings.max_epipolar_px`` and its
    midpoint triangulation lies between ``min_depth_m`` and ``max_depth_m`` in front of both cameras."""
    rays0 = rig.rays_left(uv_left)
    rays1 = rig.rays_right(uv_right)
    residual = rig.epipolar_error_px(rays0, rays1)
    points, z0, z1 = rig.triangulate(rays0, rays1)
    epi = np.isfinite(residual) & (residual <= settings.max_epipolar_px)
    with np.errstate(invalid="ignore"):
        depth_ok = (z0 >= settings.min_depth_m) & (z0 <= settings.max_depth_m) & (z1 >= settings.min_depth_m)
    return StereoCheck(accepted=epi & depth_ok, epipolar_inlier=epi, epipolar_px=residual, points_C0=points)
