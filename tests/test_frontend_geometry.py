"""Front-end geometry and association on synthetic data: epipolar residual, triangulation, Hamming matching,
mutual best, the four-way check, the motion check (PnP RANSAC and predicted pose) and the landmark map."""

import numpy as np
import pytest

from slamlens.frontend.brisk_tracker import BriskTracker
from slamlens.frontend.descriptor_matching import mutual_best, window_pairs
from slamlens.frontend.landmark_map import LandmarkMap
from slamlens.frontend.motion_check import check_motion, reprojection_errors_px
from slamlens.frontend.settings import FrontendSettings
from slamlens.frontend.stereo_check import check_stereo_pairs
from slamlens.frontend.stereo_geometry import (epipolar_error_px, rays, rectified_rows, right_from_left,
                                              triangulate_matches)  # fmt: skip
from slamlens.io.calibration import CameraCalibration, stereo_rig
from slamlens.lie import se3_exp


def euroc_like_rig():
    """A rig shaped like EuRoC's (11 cm baseline, slight rotation, radial-tangential distortion)."""
    left = CameraCalibration(np.array([458.654, 457.296, 367.215, 248.375]), "radial-tangential",
                             np.array([-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]), 752, 480)  # fmt: skip
    right = CameraCalibration(np.array([457.587, 456.134, 379.999, 255.238]), "radial-tangential",
                              np.array([-0.28368365, 0.07451284, -0.00010473, -3.555907e-05]), 752, 480)  # fmt: skip
    T_C0C1 = se3_exp(np.array([0.01, -0.02, 0.003, 0.11, -0.001, 0.002]))
    right.T_BC = left.T_BC @ T_C0C1
    return stereo_rig(left, right)


def visible_points(rig, rng, n):
    """Random points 1-10 m in front of C0 that project into both images; their pixels in both."""
    pts = np.column_stack([rng.uniform(-3, 3, 4 * n), rng.uniform(-2, 2, 4 * n), rng.uniform(1, 10, 4 * n)])
    uv0, ok0 = rig.left.project(pts)
    T_C1C0 = right_from_left(rig)
    p1 = pts @ T_C1C0[:3, :3].T + T_C1C0[:3, 3]
    uv1, ok1 = rig.right.project(p1)
    inside = ok0 & ok1
    for uv in (uv0, uv1):
        inside &= (uv[:, 0] > 5) & (uv[:, 0] < 746) & (uv[:, 1] > 5) & (uv[:, 1] < 474)
    idx = np.flatnonzero(inside)[:n]
    return pts[idx], uv0[idx], uv1[idx]


def test_true_correspondences_have_zero_epipolar_error_and_triangulate_exactly(rng):
    rig = euroc_like_rig()
    pts, uv0, uv1 = visible_points(rig, rng, 200)
    rays0, rays1 = rays(rig.left, uv0), rays(rig.right, uv1)
    assert np.max(epipolar_error_px(rig, rays0, rays1)) < 1e-6
    tri, ok = triangulate_matches(rig, uv0, uv1, min_depth=0.5, max_depth=20.0)
    assert ok.all()
    np.testing.assert_allclose(tri, pts, atol=1e-7)
    assert np.median(epipolar_error_px(rig, rays0, np.roll(rays1, 1, axis=0))) > 5  # wrong pairs are far off


def test_epipolar_error_is_pixel_equivalent(rng):
    # The EuRoC epipolar lines are nearly horizontal, so moving the right pixel 3 px vertically moves it about
    # 3 px off its line; distortion stretches the undistorted plane by at most ~25% at these image positions.
    rig = euroc_like_rig()
    _, uv0, uv1 = visible_points(rig, rng, 200)
    central = np.linalg.norm(uv1 - [376, 240], axis=1) < 150
    err = epipolar_error_px(rig, rays(rig.left, uv0[central]), rays(rig.right, uv1[central] + [0.0, 3.0]))
    assert np.all((err > 2.4) & (err < 3.8))
    # Sliding along the line (a disparity change) is not an epipolar error.
    err = epipolar_error_px(rig, rays(rig.left, uv0), rays(rig.right, uv1 + [3.0, 0.0]))
    assert np.median(err) < 0.3


def test_rectified_rows_agree_on_the_epipolar_line_and_gate_no_epipolar_inlier(rng):
    # BRISK's stereo matching searches a window of 2 x max_epipolar_px in rectified rows: it must contain every
    # pair the epipolar test would accept.
    rig = euroc_like_rig()
    _, uv0, uv1 = visible_points(rig, rng, 300)
    row0, row1 = rectified_rows(rig, rays(rig.left, uv0), rays(rig.right, uv1))
    assert np.max(np.abs(row0 - row1)) < 1e-6
    moved = uv1 + rng.uniform(-6.0, 6.0, uv1.shape)
    rays0, rays1 = rays(rig.left, uv0), rays(rig.right, moved)
    err = epipolar_error_px(rig, rays0, rays1)
    row0, row1 = rectified_rows(rig, rays0, rays1)
    inlier = err <= 2.0
    assert inlier.sum() > 50 and (~inlier).sum() > 50
    assert np.all(np.abs(row0 - row1)[inlier] <= 4.0)
    assert np.median(np.abs(row0 - row1)[~inlier]) > 2.0


def test_stereo_check_rejects_off_line_behind_and_too_far(rng):
    rig = euroc_like_rig()
    settings = FrontendSettings(max_epipolar_px=1.0, min_depth_m=0.5, max_depth_m=8.0)
    pts, uv0, uv1 = visible_points(rig, rng, 100)
    uv1 = uv1.copy()
    uv1[:10, 1] += 5.0  # off the epipolar line
    check = check_stereo_pairs(rig, uv0, uv1, settings)
    assert not check.accepted[:10].any() and not check.epipolar_inlier[:10].any()
    T_C1C0 = right_from_left(rig)
    depth_right = (pts[10:] @ T_C1C0[:3, :3].T + T_C1C0[:3, 3])[:, 2]
    expected = (pts[10:, 2] <= 8.0) & (pts[10:, 2] >= 0.5) & (depth_right <= 8.0) & (depth_right >= 0.5)
    np.testing.assert_array_equal(check.accepted[10:], expected)
    # Right pixel on the wrong side (negative disparity): on the line, but the rays meet behind the cameras.
    _, uv0, uv1 = visible_points(rig, rng, 20)
    d = uv0 - uv1
    check = check_stereo_pairs(rig, uv0, uv0 + d, settings)
    assert not check.accepted.any()


def test_zero_baseline_rig_is_refused():
    left = CameraCalibration(np.array([458.654, 457.296, 367.215, 248.375]), "none", np.zeros(4), 752, 480)
    with pytest.raises(ValueError, match="zero baseline"):
        stereo_rig(left, left)


def _reference_mutual_best(a, b, max_distance, allowed=None):
    d = np.array([[np.unpackbits(x ^ y).sum() for y in b] for x in a], dtype=float)
    if allowed is not None:
        d[~allowed] = np.inf
    best_b, best_a = d.argmin(axis=1), d.argmin(axis=0)
    return {(i, int(best_b[i])) for i in range(len(a)) if best_a[best_b[i]] == i and d[i, best_b[i]] <= max_distance}


def test_mutual_best_matches_a_brute_force_reference(rng):
    a = rng.integers(0, 256, (30, 64), dtype=np.uint8)
    picked = rng.permutation(30)[:20]
    b = np.vstack([flip_bits(a[k:k + 1], rng, int(c)) for k, c in zip(picked, rng.integers(0, 120, 20))]
                  + [rng.integers(0, 256, (10, 64), dtype=np.uint8)])
    every = [x.ravel() for x in np.meshgrid(np.arange(30), np.arange(30), indexing="ij")]
    for max_distance in (90, 40, 0):
        expected = _reference_mutual_best(a, b, max_distance)
        for i, j in (mutual_best(a, b, max_distance), mutual_best(a, b, max_distance, pairs=every)):
            assert set(zip(i.tolist(), j.tolist())) == expected
    allowed = rng.random((30, 30)) < 0.7
    expected = _reference_mutual_best(a, b, 90, allowed)
    for i, j in (mutual_best(a, b, 90, allowed), mutual_best(a, b, 90, pairs=np.nonzero(allowed))):
        assert set(zip(i.tolist(), j.tolist())) == expected
    none = (np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64))
    assert len(i) > 5 and mutual_best(a, b[:0], 90)[0].size == 0 and mutual_best(a, b, 90, pairs=none)[0].size == 0


def test_window_pairs_are_exactly_the_pairs_within_the_radius(rng):
    keys_a, keys_b = rng.uniform(0, 100, 40), rng.uniform(0, 100, 55)
    keys_a[:3] = keys_b[:3] + 5.0  # pairs on the boundary are in
    i, j = window_pairs(keys_a, keys_b, 5.0)
    expected = {(p, q) for p in range(40) for q in range(55) if abs(keys_a[p] - keys_b[q]) <= 5.0}
    assert set(zip(i.tolist(), j.tolist())) == expected and len(i) == len(expected) > 40
    assert window_pairs(keys_a, keys_b[:0], 5.0)[0].size == 0


def flip_bits(desc, rng, count):
    out = desc.copy()
    for row in out:
        for bit in rng.choice(512, count, replace=False):
            row[bit // 8] ^= np.uint8(1 << (bit % 8))
    return out


def test_four_way_check_needs_both_images_to_agree(rng):
    rig = euroc_like_rig()
    tracker = BriskTracker(rig, FrontendSettings())
    n = 6
    prev_l = rng.integers(0, 256, (n, 64), dtype=np.uint8)
    prev_r = rng.integers(0, 256, (n, 64), dtype=np.uint8)
    uv = rng.uniform(100, 400, (n, 2))
    tracker._previous = (np.arange(10, 10 + n), uv, uv - [20, 0], prev_l, prev_r)
    cur_l, cur_r = flip_bits(prev_l, rng, 20), flip_bits(prev_r, rng, 20)
    # Feature 4's right descriptor now looks like feature 5's: left says 4 -> 4, right says 5 -> 4.
    cur_r[4] = flip_bits(prev_r[5:6], rng, 5)[0]
    cur_r[5] = rng.integers(0, 256, 64, dtype=np.uint8)
    k, m = tracker.four_way_matches(uv + 2.0, uv - [18, 0], cur_l, cur_r)
    assert sorted(zip(k.tolist(), m.tolist())) == [(0, 0), (1, 1), (2, 2), (3, 3)]
    # Beyond the search radius nothing matches.
    k, m = tracker.four_way_matches(uv + 500.0, uv + 500.0, cur_l, cur_r)
    assert k.size == 0


def test_motion_check_pnp_recovers_pose_and_rejects_outliers(rng):
    rig = euroc_like_rig()
    settings = FrontendSettings(max_reprojection_px=2.0)
    T_WC0 = se3_exp(np.array([0.05, -0.1, 0.02, 0.3, -0.2, 0.1]))
    pts_C, uv0, uv1 = visible_points(rig, rng, 120)
    pts_W = pts_C @ T_WC0[:3, :3].T + T_WC0[:3, 3]
    uv0 = uv0 + rng.normal(0, 0.3, uv0.shape)
    uv0[:15] += rng.uniform(15, 40, (15, 2))  # gross mismatches
    check = check_motion(rig, pts_W, uv0, uv1, settings)
    assert check.method == "pnp-ransac"
    np.testing.assert_array_equal(check.inliers[:15], False)
    assert check.inliers[15:].mean() > 0.95
    assert np.abs(check.T_WC0 - T_WC0).max() < 5e-3
    # With the true pose given as the prediction, the same matches are rejected by reprojection alone.
    predicted = check_motion(rig, pts_W, uv0, uv1, settings, predicted_T_WC0=T_WC0)
    assert predicted.method == "predicted"
    np.testing.assert_array_equal(predicted.inliers[:15], False)
    err = reprojection_errors_px(rig, T_WC0, pts_W[15:], uv0[15:], uv1[15:])
    np.testing.assert_array_equal(predicted.inliers[15:], err <= 2.0)
    # Too few matches for PnP: nothing is rejected and the pose stays unknown.
    few = check_motion(rig, pts_W[:4], uv0[:4], uv1[:4], settings)
    assert few.method == "none" and few.T_WC0 is None and few.inliers.all()


def test_landmark_map_two_way_lookup():
    m = LandmarkMap()
    a = m.create([[0, 0, 1], [1, 0, 1]])
    b = m.create([[0, 1, 2]])
    m.observe(0, a)
    m.observe(1, np.concatenate([a[:1], b]))
    assert list(a) == [0, 1] and list(b) == [2]
    assert m.frames_seeing(0) == [0, 1] and m.frames_seeing(1) == [0] and m.frames_seeing(2) == [1]
    np.testing.assert_array_equal(m.landmarks_seen_in(1), [0, 2])
    assert m.landmarks_seen_in(5).size == 0
    m.set_positions([2], [[3.0, 3.0, 3.0]])
    np.testing.assert_array_equal(m.positions_of([2, 0]), [[3, 3, 3], [0, 0, 1]])
    np.testing.assert_array_equal(np.sort(m.track_lengths()), [1, 1, 2])
    with pytest.raises(KeyError):
        m.set_positions([9], [[0, 0, 0]])
