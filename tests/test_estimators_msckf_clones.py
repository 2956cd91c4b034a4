"""The MSCKF's pose-only clones (P1 Alg. 2 / 9; clones=pose, the msckf/imsckf default) against clones that keep
velocity and bias (clones=full): the same estimate up to relinearization, in the traditional and the
right-invariant chart (SE(3) clones with a right-invariant error, cost/split_nav_state_residual.hpp)."""

import pytest

from estimator_streams import run_ate
from slamlens.estimators.presets import resolve
from slamlens.estimators.runner import run_stream


def test_msckf_presets_use_pose_only_clones():
    assert resolve("msckf").clones == resolve("imsckf").clones == "pose"
    assert resolve("swf").clones == "full"


# Marginalizing a clone's velocity and bias early only freezes their linearization (the IMU residual enters the
# prior at the propagation, as in an EKF). Measured on this 3 s stereo replay (seed 3, 1 px): msckf 14.593 mm
# (full) vs 14.594 mm (pose), imsckf 14.606 mm both; on the 4 s mono torus 26.954 vs 26.938 mm.
@pytest.mark.parametrize("preset", ["msckf", "imsckf"])
def test_pose_only_clones_agree_with_full_clones(preset, noisy_replay, tmp_path):
    run_stream(noisy_replay, tmp_path / "pose", preset, ["clones=pose"], progress=False)
    run_stream(noisy_replay, tmp_path / "full", preset, ["clones=full"], progress=False)
    pose, full = run_ate(tmp_path / "pose")[0].translation_rmse_m, run_ate(tmp_path / "full")[0].translation_rmse_m
    assert abs(pose - full) < 0.02 * full, (pose, full)


@pytest.mark.parametrize("preset", ["msckf", "imsckf"])
def test_right_invariant_pose_clones_agree_with_full_clones(preset, noisy_replay, tmp_path):
    ri = ["chart=right_invariant", "imu_jacobians=identity", "prior_jacobian=fixed"]
    run_stream(noisy_replay, tmp_path / "pose", preset, [*ri, "clones=pose"], progress=False)
    run_stream(noisy_replay, tmp_path / "full", preset, [*ri, "clones=full"], progress=False)
    pose, full = run_ate(tmp_path / "pose")[0].translation_rmse_m, run_ate(tmp_path / "full")[0].translation_rmse_m
    assert abs(pose - full) < 0.02 * full, (pose, full)


def test_pose_only_clones_need_msckf_landmarks(noisy_replay, tmp_path):
    with pytest.raises(ValueError, match="clones applies only with landmarks=msckf"):
        run_stream(noisy_replay, tmp_path / "swf", "swf", ["clones=pose"], progress=False)


def test_sliding_clones_leave_one_per_frame(noisy_replay):
    """marginalize=msckf_sliding (OpenVINS's): the window fills up to `window` clones and then holds exactly
    that many after every frame (msckf_third drops a third at once, so its count saws between n - 2 and n)."""
    import itertools

    from slamlens.estimators.runner import engine_for, step_engine
    from slamlens.io.stream import Stream

    stream = Stream.open(noisy_replay)
    counts = {}
    for policy in ("msckf_sliding", "msckf_third"):
        engine = engine_for(stream, "msckf", [f"marginalize={policy}", "window=6"])
        counts[policy] = [step_engine(engine, stream, f)[0].states_in_window for f in itertools.islice(stream, 30)]
    assert counts["msckf_sliding"] == [min(k + 1, 6) for k in range(30)]
    assert min(counts["msckf_third"][10:]) < 6


def test_the_sliding_msckf_is_as_accurate_as_the_msckf(noisy_replay, tmp_path):
    run_stream(noisy_replay, tmp_path / "sliding", "fej-msckf", progress=False)
    run_stream(noisy_replay, tmp_path / "third", "msckf", progress=False)
    sliding, third = (run_ate(tmp_path / k)[0].translation_rmse_m for k in ("sliding", "third"))
    assert sliding < 0.06 and sliding < 1.5 * third, (sliding, third)


def test_the_sliding_msckf_gate_keeps_every_view_of_gaussian_noise(noisy_replay, tmp_path):
    """fej-msckf gates at 5 x the 95 % quantile (OpenVINS's chi2_multipler): with 1 px Gaussian noise and no
    outliers it drops nothing (P(chi2_2 > 29.96) = 3e-7 a view), where the 95 % gate drops good views."""
    import json

    def rejected(name, overrides):
        run_stream(noisy_replay, tmp_path / name, "fej-msckf", overrides, progress=False)
        return json.loads((tmp_path / name / "run.json").read_text())["health"]["landmarks_rejected"]

    assert rejected("preset", []) == 0
    assert rejected("gate95", ["gating_chi2=5.991"]) > 0
