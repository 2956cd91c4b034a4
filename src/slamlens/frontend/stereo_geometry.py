"""Stereo geometry of the calibrated rig (:class:`slamlens.models.StereoRig`): undistortion to normalized rays,
the epipolar test, and triangulation of a frame's matches.

Everything here works on rays ``(x, y, 1)`` from ``Camera.unproject``, so the lens distortion is removed before
any geometry. The epipolar constraint is ``x1^T E x0 = 0`` with the essential matrix ``E = [t]_x R`` of
``T_C1C0 = T_BC1^-1 T_BC0`` (Hartley & Zisserman, eq. 9.12); its residual is the distance of each ray from the
other's epipolar line on the normalized plane, scaled by the focal length so that thresholds are in
(undistorted) pixels. Triangulation is the C++ ``triangulate_stereo`` (DLT, then Gauss-Newton on the pixel
error of both views), one call per frame.
"""

import numpy as np

from slamlens.models import triangulate_stereo_matches


def skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def right_from_left(rig):
    """``T_C1C0``: maps points of the left camera frame C0 into the right camera frame C1 (4x4)."""
    return np.linalg.inv(rig.T_BC_right) @ rig.T_BC_left


def focal_px(camera):
    """Pixels per unit of normalized image plane, for pixel-equivalent thresholds."""
    return float(np.mean(camera.intrinsics[:2]))


def essential_matrix(rig):
    T_C1C0 = right_from_left(rig)
    return skew(T_C1C0[:3, 3]) @ T_C1C0[:3, :3]


def rays(camera, uv):
    """Rays of pixels; pixels whose undistortion fails (outside the invertible region) get NaN rays."""
    uv = np.asarray(uv, dtype=float).reshape(-1, 2)
    if uv.shape[0] == 0:
        return np.empty((0, 3))
    try:
        return camera.unproject(uv)
    except RuntimeError:
        out = np.full((uv.shape[0], 3), np.nan)
        for i, p in enumerate(uv):
            try:
                out[i] = camera.unproject(p[None])[0]
            except RuntimeError:
                pass
        return out


def epipolar_error_px(rig, rays0, rays1):
    """Per pair, the larger of the two point-to-epipolar-line distances, in pixel-equivalent units.

    ``rays0`` (N x 3) in C0, ``rays1`` (N x 3) in C1, both with z = 1. Residual ``e = x1^T E x0``; the line
    of x0 in image 1 is ``l1 = E x0``, so the distance there is ``|e| / ||l1[:2]||`` (and ``E^T x1`` in 0).
    """
    essential = essential_matrix(rig)
    rays0 = np.asarray(rays0, dtype=float).reshape(-1, 3)
    rays1 = np.asarray(rays1, dtype=float).reshape(-1, 3)
    l1 = rays0 @ essential.T
    l0 = rays1 @ essential
    e = np.abs(np.sum(rays1 * l1, axis=1))
    with np.errstate(divide="ignore", invalid="ignore"):
        d1 = e / np.linalg.norm(l1[:, :2], axis=1) * focal_px(rig.right)
        d0 = e / np.linalg.norm(l0[:, :2], axis=1) * focal_px(rig.left)
    return np.nan_to_num(np.maximum(d0, d1), nan=np.inf)


def triangulate_matches(rig, uv_left, uv_right, min_depth, max_depth):
    """The left-camera points of a frame's stereo matches (N x 2 pixels each) and the mask of those accepted:
    in front of both cameras, with depth in ``[min_depth, max_depth]`` in each. The epipolar test bounds the
    pixel error, so there is no parallax or reprojection gate here."""
    points, status = triangulate_stereo_matches(rig, uv_left, uv_right, min_parallax_deg=0.0, min_depth=min_depth,
                                                max_depth=max_depth, max_reprojection_px=np.inf)  # fmt: skip
    return points, np.array([s == "ok" for s in status], dtype=bool).reshape(-1)


def rectified_rows(rig, rays0, rays1):
    """Row coordinate (pixel-equivalent) of left rays ``rays0`` (in C0) and right rays ``rays1`` (in C1) after a
    common rectifying rotation that puts the baseline on the x axis: a pair on each other's epipolar line has the
    same row, so a row window of a few pixels is a cheap superset of the epipolar test."""
    T_C1C0 = right_from_left(rig)
    R = T_C1C0[:3, :3]
    baseline = -R.T @ T_C1C0[:3, 3]  # the right camera's center in C0
    x = baseline / np.linalg.norm(baseline)
    y = np.cross([0.0, 0.0, 1.0], x)
    y /= np.linalg.norm(y)
    rect = np.vstack([x, y, np.cross(x, y)])
    r0 = np.asarray(rays0, dtype=float).reshape(-1, 3) @ rect.T
    r1 = np.asarray(rays1, dtype=float).reshape(-1, 3) @ (rect @ R.T).T
    with np.errstate(divide="ignore", invalid="ignore"):
        return r0[:, 1] / r0[:, 2] * focal_px(rig.left), r1[:, 1] / r1[:, 2] * focal_px(rig.left)
