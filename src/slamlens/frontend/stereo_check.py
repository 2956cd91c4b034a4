"""The stereo acceptance test shared by both trackers: epipolar residual, then depth in front of both cameras."""

from dataclasses import dataclass

import numpy as np

from slamlens.frontend.stereo_geometry import epipolar_error_px, rays, triangulate_matches


@dataclass
class StereoCheck:
    """Per candidate pair: ``accepted`` mask, ``epipolar_px`` residual, ``points_C0`` triangulated (N x 3; NaN
    for pairs that failed the epipolar test)."""

    accepted: np.ndarray
    epipolar_inlier: np.ndarray
    epipolar_px: np.ndarray
    points_C0: np.ndarray


def check_stereo_pairs(rig, uv_left, uv_right, settings):
    """Accept a left/right pixel pair when its epipolar residual is below ``settings.max_epipolar_px`` and its
    triangulated point lies between ``min_depth_m`` and ``max_depth_m`` in front of both cameras."""
    uv_left = np.asarray(uv_left, dtype=float).reshape(-1, 2)
    uv_right = np.asarray(uv_right, dtype=float).reshape(-1, 2)
    residual = epipolar_error_px(rig, rays(rig.left, uv_left), rays(rig.right, uv_right))
    epi = np.isfinite(residual) & (residual <= settings.max_epipolar_px)
    points = np.full((len(residual), 3), np.nan)
    accepted = np.zeros(len(residual), dtype=bool)
    points[epi], accepted[epi] = triangulate_matches(rig, uv_left[epi], uv_right[epi], settings.min_depth_m,
                                                     settings.max_depth_m)  # fmt: skip
    return StereoCheck(accepted=accepted, epipolar_inlier=epi, epipolar_px=residual, points_C0=points)
