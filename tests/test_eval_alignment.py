"""Umeyama alignment recovers a known transform exactly; association pairs stamps like evo."""

import numpy as np
import pytest
from eval_samples import perturbed, smooth_trajectory, transformed

from slamlens import lie
from slamlens.eval import absolute_trajectory_error, align, associate, associate_indices
from slamlens.io.tum import Trajectory

R_KNOWN = lie.so3_exp([0.4, -0.9, 1.3])
T_KNOWN = np.array([1.5, -2.0, 0.7])


def test_sim3_recovers_scale_rotation_translation():
    ref = smooth_trajectory()
    # est = inverse similarity of ref, so aligning est onto ref must return (s, R, t) exactly.
    s = 1.7
    est = transformed(ref, 1 / s, R_KNOWN.T, -R_KNOWN.T @ T_KNOWN / s)
    a = align(ref, est, "sim3")
    assert a.s == pytest.approx(s, rel=1e-12)
    np.testing.assert_allclose(a.R, R_KNOWN, atol=1e-12)
    np.testing.assert_allclose(a.t, T_KNOWN, atol=1e-11)
    result = absolute_trajectory_error(ref, est, "sim3")
    assert result.translation_rmse_m < 1e-11 and result.rotation_rmse_deg < 1e-6


def test_se3_recovers_rotation_translation():
    ref = smooth_trajectory(seed=1)
    est = transformed(ref, 1.0, R_KNOWN.T, -R_KNOWN.T @ T_KNOWN)
    a = align(ref, est, "se3")
    assert a.s == 1.0
    np.testing.assert_allclose(a.R, R_KNOWN, atol=1e-12)
    np.testing.assert_allclose(a.t, T_KNOWN, atol=1e-11)


def test_posyaw_recovers_yaw_and_translation_and_ignores_other_rotation():
    ref = smooth_trajectory(seed=2)
    Rz = lie.so3_exp([0.0, 0.0, 2.5])  # beyond pi/2, so a small-angle shortcut would fail
    est = transformed(ref, 1.0, Rz.T, -Rz.T @ T_KNOWN)
    a = align(ref, est, "posyaw")
    np.testing.assert_allclose(a.R, Rz, atol=1e-12)
    np.testing.assert_allclose(a.t, T_KNOWN, atol=1e-11)
    # With a roll/pitch component present, posyaw cannot undo it: its error must stay above se3's.
    tilted = transformed(ref, 1.0, R_KNOWN.T, -R_KNOWN.T @ T_KNOWN)
    assert absolute_trajectory_error(ref, tilted, "posyaw").translation_rmse_m > 0.1
    assert absolute_trajectory_error(ref, tilted, "se3").translation_rmse_m < 1e-10


def test_posyaw_is_the_least_squares_optimum_over_yaw():
    ref = smooth_trajectory(seed=3)
    est = perturbed(transformed(ref, 1.0, lie.so3_exp([0, 0, 0.8]), T_KNOWN), seed=4, sigma_p=0.2)
    a = align(ref, est, "posyaw")
    best = np.sum((ref.p - (est.p @ a.R.T + a.t)) ** 2)
    for d_yaw in (-1e-3, 1e-3):  # any other yaw (with its optimal translation) must cost more
        Rz = lie.so3_exp([0, 0, d_yaw]) @ a.R
        t = ref.p.mean(0) - Rz @ est.p.mean(0)
        assert np.sum((ref.p - (est.p @ Rz.T + t)) ** 2) > best


def test_none_is_identity_and_unknown_method_is_rejected():
    ref = smooth_trajectory()
    a = align(ref, ref, "none")
    np.testing.assert_array_equal(a.matrix(), np.eye(4))
    with pytest.raises(ValueError, match="unknown alignment"):
        align(ref, ref, "sim2")


def test_collinear_points_are_reported_degenerate():
    n = 10
    line = Trajectory(t=np.arange(n, dtype=float), p=np.outer(np.arange(n), [1.0, 0, 0]),
                      q_wxyz=np.tile([1.0, 0, 0, 0], (n, 1)))  # fmt: skip
    with pytest.raises(ValueError, match="collinear"):
        align(line, line, "se3")


def test_association_nearest_within_max_diff():
    t_ref = np.array([0.0, 0.1, 0.2, 0.3, 0.4])
    t_est = np.array([0.004, 0.105, 0.25, 0.41])  # 0.25 ties between 0.2 and 0.3: evo picks the earlier
    i_ref, i_est = associate_indices(t_ref, t_est, max_diff=0.01)
    np.testing.assert_array_equal(i_ref, [0, 1, 4])
    np.testing.assert_array_equal(i_est, [0, 1, 3])
    i_ref, i_est = associate_indices(t_ref, t_est, max_diff=0.05)
    np.testing.assert_array_equal(i_ref, [0, 1, 2, 4])


def test_association_failure_names_time_ranges():
    ref = smooth_trajectory()
    est = Trajectory(t=ref.t + 100.0, p=ref.p, q_wxyz=ref.q_wxyz)
    with pytest.raises(ValueError, match="no timestamps match"):
        associate(ref, est)
