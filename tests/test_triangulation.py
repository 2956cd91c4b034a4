"""Triangulation: multi-view and stereo recover the point; each gate rejects with its own status."""

import numpy as np
import pytest

from euroc_head import stereo_rig
from slamlens.lie import so3_exp
from slamlens.models import (Camera, inverse_depth_from_point, point_from_inverse_depth,
                             triangulate, triangulate_stereo)



@pytest.fixture(scope="module")
def rig():
    return stereo_rig()


def camera_poses(n, spacing=0.3):
    """Cameras along world x, looking along +z, slightly rotated."""
    poses = []
    for k in range(n):
        T = np.eye(4)
        T[:3, :3] = so3_exp([0.02 * k, -0.03 * k, 0.01])
        T[:3, 3] = [spacing * k, 0.05 * k, 0.0]
        poses.append(T)
    return poses


def observe(cam, poses, p_W, noise=0.0, rng=None):
    uv = []
    for T in poses:
        p_C = T[:3, :3].T @ (p_W - T[:3, 3])
        pix, ok = cam.project(p_C[None, :])
        assert ok[0]
        uv.append(pix[0] + (rng.normal(0, noise, 2) if noise else 0.0))
    return np.array(uv)


def test_multiview_recovers_point(rig):
    p_W = np.array([0.4, -0.3, 5.0])
    poses = camera_poses(5)
    res = triangulate(rig.left, poses, observe(rig.left, poses, p_W))
    assert res.status == "ok"
    np.testing.assert_allclose(res.point, p_W, atol=1e-8)
    assert res.max_reprojection_px < 1e-6


def test_multiview_with_noise_refines_below_linear_error(rig):
    rng = np.random.default_rng(4)
    p_W = np.array([-0.5, 0.2, 6.0])
    poses = camera_poses(6)
    res = triangulate(rig.left, poses, observe(rig.left, poses, p_W, noise=0.5, rng=rng))
    assert res.status == "ok" and res.iterations >= 1
    # 0.5 px noise over a 1.5 m baseline at 6 m: depth uncertainty ~ 6^2 / (458 * 1.5) * 0.5 ~ 0.03 m.
    assert np.linalg.norm(res.point - p_W) < 0.15
    assert res.max_reprojection_px < 2.0


def test_stereo_recovers_point_in_left_frame(rig):
    p_L = np.array([0.3, 0.1, 3.0])
    T_LR = rig.T_left_right
    uv_l, ok_l = rig.left.project(p_L[None, :])
    p_R = T_LR[:3, :3].T @ (p_L - T_LR[:3, 3])
    uv_r, ok_r = rig.right.project(p_R[None, :])
    assert ok_l[0] and ok_r[0]
    res = triangulate_stereo(rig, uv_l[0], uv_r[0])
    assert res.status == "ok"
    np.testing.assert_allclose(res.point, p_L, atol=1e-8)
    # 11 cm baseline at 3 m: about 2.1 degrees of parallax.
    assert res.parallax_deg == pytest.approx(np.degrees(np.arctan2(0.11, 3.0)), abs=0.2)


def test_rejection_statuses(rig):
    cam = rig.left
    p_W = np.array([0.2, 0.1, 5.0])
    poses = camera_poses(3)
    uv = observe(cam, poses, p_W)
    assert triangulate(cam, poses[:1], uv[:1]).status == "too_few_views"
    assert triangulate(cam, poses, uv, min_parallax_deg=20.0).status == "low_parallax"
    assert triangulate(cam, poses, uv, max_depth=3.0).status == "depth_out_of_range"
    assert triangulate(cam, poses, uv, min_depth=6.0).status == "depth_out_of_range"
    bad = uv.copy()
    bad[1] += [15.0, -12.0]  # an outlier in one view
    assert triangulate(cam, poses, bad).status == "large_reprojection_error"
    with pytest.raises(ValueError):
        triangulate(cam, poses, uv, min_depth=5.0, max_depth=1.0)
    # Identical rays from one place: no parallax at all.
    same = [poses[0]] * 3
    assert triangulate(cam, same, observe(cam, same, p_W)).status == "low_parallax"


def test_behind_camera():
    """Two rays that meet behind the second camera (it looks away from the point along its ray)."""
    cam = Camera(np.array([400.0, 400.0, 320.0, 240.0]), "none", np.zeros(4), 640, 480)
    p_W = np.array([0.0, 0.0, 5.0])
    poses = camera_poses(2, spacing=1.0)
    uv = observe(cam, poses, p_W)
    # Rotating camera 2 by pi about its own z and flipping its optical axis (x, y, z) -> (-x, y, -z) keeps the
    # pixel of every point on the mirrored ray: (-x)/(-z) = x/z. The intersection is then behind it.
    flipped = [poses[0], poses[1] @ np.diag([-1.0, 1.0, -1.0, 1.0])]
    p_C = flipped[1][:3, :3].T @ (2 * flipped[1][:3, 3] - p_W - flipped[1][:3, 3])
    assert p_C[2] > 0  # the mirrored point is in front, so its pixel exists
    uv[1] = observe(cam, [flipped[1]], 2 * flipped[1][:3, 3] - p_W)[0]
    assert triangulate(cam, flipped, uv).status == "behind_camera"


def test_inverse_depth_conversions():
    p = np.array([0.4, -0.2, 2.5])
    l = inverse_depth_from_point(p)
    np.testing.assert_allclose(l, [0.16, -0.08, 0.4], atol=1e-15)
    np.testing.assert_allclose(point_from_inverse_depth(l), p, atol=1e-15)
    with pytest.raises(ValueError):
        inverse_depth_from_point(np.array([0.0, 0.0, -1.0]))
