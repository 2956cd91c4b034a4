"""Every preset runs on the simulated streams; with noise off it recovers the truth, with noise its error stays
below a measured bound; failures are reported with the frame and reason, not as NaNs."""

import numpy as np
import pytest

from estimator_streams import hover_stream, read_health, run_ate, without_observations
from slamlens.estimators.presets import PRESETS
from slamlens.estimators.runner import run_stream
from slamlens.io.run_output import read_run_output


# Noise-free bound. The simulator's IMU is the exact derivative of a quintic spline; the engine integrates the
# samples with the midpoint rule at 200 Hz, an O(dt^2) scheme whose position error over a 0.05 s frame interval
# is ~1e-5 m. What remains is that discretization, propagated through the window: measured 4e-4 m (SWF-type,
# EKF, FLS, batch, and the MSCKF with either clone model), 1.5e-3 m (OKVIS: it drops non-keyframe visual terms)
# over 3 s. The MSCKF bound keeps the 5e-3 m of an earlier engine that measured 2.2e-3 m. A wrong Jacobian,
# chart or time alignment gives centimetres to metres here.
CLEAN_BOUND_M = {"msckf": 5e-3, "imsckf": 5e-3, "fej-msckf": 5e-3, "okvis": 4e-3}


# fls and ri-fls re-anchor their landmarks by default (a wrong re-anchored value or a residual re-added on the
# wrong states would leave a reprojection error no noise explains); ri-fls smart measured 3.6e-4 m.
@pytest.mark.parametrize("preset, overrides", [(p, []) for p in PRESETS] + [("ri-fls", ["landmarks=smart"])])
def test_every_preset_recovers_a_noise_free_trajectory(preset, overrides, clean_replay, tmp_path):
    result = run_stream(clean_replay, tmp_path / preset, preset, overrides, progress=False)
    assert result.failure == ""
    ate, out = run_ate(tmp_path / preset)
    assert len(out.trajectory) == 61
    assert ate.translation_rmse_m < CLEAN_BOUND_M.get(preset, 1.5e-3), ate.translation_rmse_m
    assert ate.rotation_rmse_deg < 0.05
    assert np.all(np.isfinite(out.covariance.covariance))


# With 1 px noise and the ADIS16448 IMU over 3 s (about 4 m travelled), measured translation RMSE (seed 3):
# 2-6 mm for the smoothers and SWF, 1-3 cm for the filters; the bound leaves a factor ~3 for other seeds.
NOISY_BOUND_M = {"ekf": 0.06, "iekf": 0.06, "msckf": 0.06, "imsckf": 0.06, "fej-msckf": 0.06}


@pytest.mark.parametrize("preset", list(PRESETS))
def test_every_preset_stays_accurate_on_a_noisy_replay(preset, noisy_replay, tmp_path):
    result = run_stream(noisy_replay, tmp_path / preset, preset, progress=False)
    assert result.failure == ""
    ate, _ = run_ate(tmp_path / preset)
    assert ate.translation_rmse_m < NOISY_BOUND_M.get(preset, 0.03), ate.translation_rmse_m


def test_losing_all_landmarks_is_reported_as_a_failed_run(clean_replay, tmp_path):
    blind = without_observations(clean_replay, tmp_path / "blind", after_frame=5)
    result = run_stream(blind, tmp_path / "run", "swf", ["window=5"], progress=False)
    assert "no usable landmarks" in result.failure and "frame" in result.failure
    out = read_run_output(tmp_path / "run")
    assert out.info["status"] == "failed" and "no usable landmarks" in out.info["message"]
    # The states up to the failure are kept, and none is NaN.
    assert 5 < len(out.trajectory) < 61
    assert np.all(np.isfinite(out.trajectory.p))


@pytest.fixture(scope="module")
def far_hover(tmp_path_factory):
    """8 s of stereo flight with a 3 s hover (frames 60-120) in a 20 m hall: hovering, the 11 cm stereo baseline
    gives the walls' points less than P1's 1 deg of parallax, so no track is usable until the flight goes on."""
    return hover_stream(tmp_path_factory.mktemp("hover") / "stream", room=((-10, -10, -2), (10, 10, 7)))


def hovering(health):
    t = health["t"] - health["t"][0]
    return (t > 3.2) & (t < 5.8)


def longest_run(flags):
    best = run = 0
    for f in flags:
        run = run + 1 if f else 0
        best = max(best, run)
    return best


def test_a_hover_without_parallax_is_bridged_not_reported_lost(far_hover, tmp_path):
    # The MSCKF uses no track for more frames than max_frames_without_landmarks (50), but its tracks are there,
    # consistent and short of parallax only: the estimator is not lost and the run goes on.
    result = run_stream(far_hover, tmp_path / "run", "msckf", progress=False)
    assert result.failure == ""
    health = read_health(tmp_path / "run")
    assert longest_run(health["used"] == 0) > 50
    assert np.all(health["low_parallax"][hovering(health)] > 0)
    ate, _ = run_ate(tmp_path / "run")
    assert ate.translation_rmse_m < 0.15, ate.translation_rmse_m
    # The same hover without any observation is a run that lost its images.
    blind = without_observations(far_hover, tmp_path / "blind", after_frame=40)
    assert "no usable landmarks for 51 frames" in run_stream(blind, tmp_path / "blind_run", "msckf",
                                                             progress=False).failure  # fmt: skip


@pytest.mark.parametrize("preset, overrides", [("fls", []), ("ri-fls", ["landmarks=smart"])])
def test_tracks_short_of_parallax_are_counted_by_every_landmark_policy(preset, overrides, far_hover, tmp_path):
    run_stream(far_hover, tmp_path / "run", preset, overrides, progress=False)
    health = read_health(tmp_path / "run")
    assert np.all(health["low_parallax"][hovering(health)] > 0)


def test_bad_settings_are_clear_errors(clean_replay, tmp_path):
    with pytest.raises(ValueError, match="unknown setting 'windw'"):
        run_stream(clean_replay, tmp_path / "x", "swf", ["windw=3"], progress=False)
    with pytest.raises(ValueError, match="landmarks=msckf goes with marginalize=msckf_third"):
        run_stream(clean_replay, tmp_path / "x", "swf", ["landmarks=msckf"], progress=False)


# P2's monocular torus (10 Hz, 40 landmarks per image, 1 px, P2 Table 1 IMU), 4 s (~9 m): measured translation
# RMSE 2.7 cm (msckf), 3.2-3.9 cm (swf, okvis, fls, ri-fls), 2.9 cm (batch). The window-of-one filters (ekf, iekf)
# are refused on mono streams (tests/test_estimators_mono_window_of_one.py; P1 runs its EKF on stereo EuRoC).
# fls and ri-fls re-anchor landmarks by default (tests/test_engine_reanchor.py).
@pytest.mark.parametrize("preset", ["msckf", "imsckf", "fej-msckf", "swf", "okvis", "fls", "ri-fls", "fej-fls",
                                    "batch"])
def test_presets_run_on_the_monocular_torus(preset, mono_torus, tmp_path):
    result = run_stream(mono_torus, tmp_path / preset, preset, progress=False)
    assert result.failure == ""
    ate, out = run_ate(tmp_path / preset)
    assert ate.translation_rmse_m < 0.1, ate.translation_rmse_m
    assert np.all(np.isfinite(out.covariance.covariance))


@pytest.fixture(scope="session")
def v101_replay(tmp_path_factory, data_dir):
    from slamlens.sim.euroc_replay import ReplayConfig, simulate_euroc_replay

    folder = tmp_path_factory.mktemp("v101") / "stream"
    simulate_euroc_replay(folder, data_dir / "euroc/groundtruth/V1_01_easy_20hz_states.csv", seed=4,
                          config=ReplayConfig(start=15.0, duration=4.0, target_per_frame=60), progress=False)
    return folder


# The real V1_01_easy flight (shared ground truth, 15-19 s: the MAV is in the air) replayed with EuRoC's stereo
# calibration, 1 px noise and the ADIS16448 IMU, 60 landmarks per frame. Measured translation RMSE (seed 4):
# batch 2.9 mm, fls/ri-fls/swf 5-6 mm, ekf/iekf 9-10 mm, msckf 13 mm, okvis 16 mm. Bound 4 cm: 2.5x the worst,
# and still far below what a wrong chart, extrinsic or time alignment gives (decimetres within 4 s).
@pytest.mark.parametrize("preset", list(PRESETS))
def test_every_preset_is_accurate_on_a_replayed_v1_01_easy(preset, v101_replay, tmp_path):
    result = run_stream(v101_replay, tmp_path / preset, preset, progress=False)
    assert result.failure == ""
    ate, _ = run_ate(tmp_path / preset)
    assert ate.translation_rmse_m < 0.04, ate.translation_rmse_m


# Landmarks anchored in a camera (inverse depth, P2 eq. 42) instead of world points. Measured: noise-free replay
# 3-6e-4 m like the world-point runs; mono torus 4 s 2.7-4.4 cm; on a 30 s torus the fixed-lag smoothers' rotation
# RMSE drops from 1.1-1.25 deg (world points) to 0.36 deg, and the frame time from ~14 to ~5-9 ms, because a
# landmark is marginalized with its anchor instead of joining a dense prior.
@pytest.mark.parametrize("preset", ["msckf", "swf", "fls", "ri-fls", "batch"])
def test_inverse_depth_landmarks(preset, clean_replay, mono_torus, tmp_path):
    run_stream(clean_replay, tmp_path / "clean", preset, ["landmark_model=inverse_depth"], progress=False)
    ate, _ = run_ate(tmp_path / "clean")
    assert ate.translation_rmse_m < CLEAN_BOUND_M.get(preset, 1.5e-3), ate.translation_rmse_m
    run_stream(mono_torus, tmp_path / "mono", preset, ["landmark_model=inverse_depth"], progress=False)
    ate, _ = run_ate(tmp_path / "mono")
    assert ate.translation_rmse_m < 0.1, ate.translation_rmse_m
