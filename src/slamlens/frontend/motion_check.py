"""Outlier rejection of frame-to-frame matches (P1 Appendix D2: "projecting the best estimate of the matched
feature onto the best estimate of the current camera pose, and rejecting matches that have a high reprojection
error").

Two ways to get that pose:
- a predicted pose ``T_WC0`` (the estimator's IMU-propagated pose, when it supplies one): reproject each
  landmark's current estimate into both cameras and reject pixel errors above the threshold;
- none given: estimate it from the matches themselves with 3-D-2-D PnP RANSAC (``cv2.solvePnPRansac`` on the
  landmark estimates and the undistorted left rays), then apply the same reprojection test with that pose.
"""

from dataclasses import dataclass

import cv2
import numpy as np

from slamlens.frontend.stereo_geometry import focal_px, rays, right_from_left


@dataclass
class MotionCheck:
    """``inliers`` mask over the matches; ``T_WC0`` the pose used (None when too few matches to estimate it);
    ``method``: 'predicted', 'pnp-ransac', or 'none' (too few matches: all kept, pose unknown)."""

    inliers: np.ndarray
    T_WC0: np.ndarray
    method: str


def reprojection_errors_px(rig, T_WC0, points_W, uv_left, uv_right):
    """Pixel error of each landmark in the left image, and in the right where ``uv_right`` is finite (the
    larger of the two); inf for points behind a camera."""
    T_C0W = np.linalg.inv(T_WC0)
    p_C0 = points_W @ T_C0W[:3, :3].T + T_C0W[:3, 3]
    T_C1C0 = right_from_left(rig)
    p_C1 = p_C0 @ T_C1C0[:3, :3].T + T_C1C0[:3, 3]
    err = _pixel_error(rig.left, p_C0, uv_left)
    has_right = np.isfinite(uv_right[:, 0])
    if has_right.any():
        err[has_right] = np.maximum(err[has_right], _pixel_error(rig.right, p_C1[has_right],
                                                                 uv_right[has_right]))  # fmt: skip
    return err


def _pixel_error(camera, points_C, uv):
    if points_C.shape[0] == 0:
        return np.empty(0)
    projected, valid = camera.project(points_C)
    err = np.linalg.norm(projected - uv, axis=1)
    err[~valid] = np.inf
    return err


def pnp_ransac(rig, points_W, uv_left, settings):
    """``T_WC0`` and the RANSAC inlier mask from landmark estimates and left pixels, or ``(None, None)``."""
    left_rays = rays(rig.left, uv_left)
    finite = np.isfinite(left_rays).all(axis=1) & np.isfinite(points_W).all(axis=1)
    if finite.sum() < settings.min_pnp_points:
        return None, None
    # Undistorted normalized coordinates with K = I, so the threshold is in units of the focal length.
    ok, rvec, tvec, inliers = cv2.solvePnPRansac(
        points_W[finite].astype(np.float64), left_rays[finite, :2].astype(np.float64), np.eye(3), None,
        iterationsCount=settings.ransac_iterations, reprojectionError=settings.max_reprojection_px / focal_px(rig.left),
        confidence=0.999, flags=cv2.SOLVEPNP_EPNP)  # fmt: skip
    if not ok or inliers is None or len(inliers) < settings.min_pnp_points:
        return None, None
    idx = np.flatnonzero(finite)[inliers.ravel()]
    # Refine on the inliers (Levenberg-Marquardt on reprojection error).
    rvec, tvec = cv2.solvePnPRefineLM(points_W[idx].astype(np.float64), left_rays[idx, :2].astype(np.float64),
                                      np.eye(3), None, rvec, tvec)  # fmt: skip
    T_CW = np.eye(4)
    T_CW[:3, :3] = cv2.Rodrigues(rvec)[0]
    T_CW[:3, 3] = tvec.ravel()
    mask = np.zeros(points_W.shape[0], dtype=bool)
    mask[idx] = True
    return np.linalg.inv(T_CW), mask


def check_motion(rig, points_W, uv_left, uv_right, settings, predicted_T_WC0=None):
    """Accept the matches consistent with one camera pose (the predicted one, or PnP RANSAC's)."""
    n = points_W.shape[0]
    if predicted_T_WC0 is not None:
        T_WC0, method = np.asarray(predicted_T_WC0, dtype=float), "predicted"
    else:
        T_WC0, _ = pnp_ransac(rig, points_W, uv_left, settings)
        method = "pnp-ransac"
        if T_WC0 is None:
            return MotionCheck(inliers=np.ones(n, dtype=bool), T_WC0=None, method="none")
    err = reprojection_errors_px(rig, T_WC0, points_W, uv_left, uv_right)
    return MotionCheck(inliers=err <= settings.max_reprojection_px, T_WC0=T_WC0, method=method)
