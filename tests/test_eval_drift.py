"""Drift vs distance (P1 Fig. 1) and RPE segments on trajectories with a known, distance-proportional error."""

import numpy as np
import pytest
from eval_samples import smooth_trajectory

from slamlens.eval import drift_vs_distance, relative_pose_error
from slamlens.eval.rpe import path_lengths, segment_pairs
from slamlens.io.tum import Trajectory


def drifting(ref, rate):
    """The reference with a position error of ``rate`` metres per metre travelled, along x."""
    d = path_lengths(ref.p)
    return Trajectory(t=ref.t.copy(), p=ref.p + np.outer(rate * d, [1.0, 0.0, 0.0]), q_wxyz=ref.q_wxyz.copy())


def test_drift_samples_every_step_with_the_known_error():
    ref = smooth_trajectory(n=2000, rate_hz=50.0)
    result = drift_vs_distance(ref, drifting(ref, 0.02), step=5.0, align_method="none")
    d = path_lengths(ref.p)
    assert result.distance_m.size == int(d[-1] // 5.0) + 1
    for k, (dist, err) in enumerate(zip(result.distance_m, result.translation_m)):
        assert dist >= 5.0 * k and (k == 0 or d[np.searchsorted(d, dist) - 1] < 5.0 * k)  # first pose past k*5 m
        assert err == pytest.approx(0.02 * dist, rel=1e-12, abs=1e-15)
    np.testing.assert_allclose(result.rotation_deg, 0.0, atol=1e-6)


def test_segment_pairs_are_consecutive_and_reach_delta():
    distance = np.array([0.0, 0.4, 0.9, 1.0, 1.6, 2.2, 2.5])
    np.testing.assert_array_equal(segment_pairs(distance, 1.0), [[0, 3], [3, 5]])
    with pytest.raises(ValueError):
        segment_pairs(distance, 0.0)


def test_rpe_translation_error_is_the_drift_rate():
    ref = smooth_trajectory(n=2000, rate_hz=50.0)
    result = relative_pose_error(ref, drifting(ref, 0.03), delta=2.0)
    # The error grows by 0.03 m per metre along a fixed world axis; RPE rotates it into the segment start
    # frame, which keeps its norm, so each segment's error is 0.03 * its length.
    np.testing.assert_allclose(result.translation_m, 0.03 * result.segment_length_m, rtol=1e-9)
    assert result.translation_percent == pytest.approx(3.0, rel=1e-9)


def test_too_short_reference_is_reported():
    ref = smooth_trajectory(n=5)
    with pytest.raises(ValueError, match="less than one RPE segment"):
        relative_pose_error(ref, ref, delta=100.0)
