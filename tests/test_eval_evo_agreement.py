"""ATE and RPE agree with the evo library on the same TUM files (association, alignment and statistics)."""

import copy

import numpy as np
import pytest
from eval_samples import perturbed, smooth_trajectory, transformed
from evo.core import metrics, sync
from evo.core.units import Unit
from evo.tools import file_interface

from slamlens import lie
from slamlens.eval import absolute_trajectory_error, relative_pose_error
from slamlens.eval.inputs import load_trajectory
from slamlens.io.tum import Trajectory, write_tum


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A 200 Hz reference and a noisy, transformed, scaled 20 Hz estimate with jittered stamps."""
    folder = tmp_path_factory.mktemp("evo")
    ref = smooth_trajectory(n=3000, seed=5, rate_hz=200.0)
    rng = np.random.default_rng(6)
    sub = np.arange(0, len(ref), 10)
    est = Trajectory(t=ref.t[sub] + rng.uniform(-0.004, 0.004, sub.size), p=ref.p[sub], q_wxyz=ref.q_wxyz[sub])
    est = perturbed(transformed(est, 0.8, lie.so3_exp([0.1, 0.2, 1.0]), np.array([1.0, 2.0, 3.0])), seed=7)
    write_tum(folder / "ref.txt", ref)
    write_tum(folder / "est.txt", est)
    return folder / "ref.txt", folder / "est.txt"


def _evo_pair(files, max_diff):
    ref = file_interface.read_tum_trajectory_file(str(files[0]))
    est = file_interface.read_tum_trajectory_file(str(files[1]))
    return sync.associate_trajectories(ref, est, max_diff=max_diff)


@pytest.mark.parametrize("method", ["se3", "sim3", "none"])
def test_ate_matches_evo_ape(files, method):
    ref, est = _evo_pair(files, 0.01)
    if method != "none":
        est.align(ref, correct_scale=method == "sim3")
    ours = absolute_trajectory_error(load_trajectory(files[0]), load_trajectory(files[1]), method, max_diff=0.01)
    assert ours.errors.t.size == ref.num_poses
    for relation, value in ((metrics.PoseRelation.translation_part, ours.translation_rmse_m),
                            (metrics.PoseRelation.rotation_angle_deg, ours.rotation_rmse_deg)):  # fmt: skip
        ape = metrics.APE(relation)
        ape.process_data((ref, est))
        # Same data, same formulas: only floating-point rounding of the SVD and TUM text differs.
        assert value == pytest.approx(ape.get_statistic(metrics.StatisticsType.rmse), rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("delta", [0.5, 2.0])
def test_rpe_matches_evo_rpe(files, delta):
    ref, est = _evo_pair(files, 0.01)
    ours = relative_pose_error(load_trajectory(files[0]), load_trajectory(files[1]), delta=delta)
    for relation, values in ((metrics.PoseRelation.translation_part, ours.translation_m),
                             (metrics.PoseRelation.rotation_angle_deg, ours.rotation_deg)):  # fmt: skip
        rpe = metrics.RPE(relation, delta=delta, delta_unit=Unit.meters, all_pairs=False, pairs_from_reference=True)
        rpe.process_data((copy.deepcopy(ref), copy.deepcopy(est)))
        assert values.size == rpe.error.size
        np.testing.assert_allclose(values, rpe.error, rtol=1e-9, atol=1e-12)
