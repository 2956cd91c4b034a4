"""The engine's landmarks=smart policy (P2 "RI-FLS smart"): the ri-fls preset with smart residuals recovers a
noise-free trajectory, stays accurate with noise (stereo replay, P2's monocular torus), and a track that cannot be
triangulated (zero parallax) contributes nothing -- the run is the same as without it -- instead of raising."""

import shutil

import numpy as np
import pytest

from estimator_streams import replay_stream
from slamlens.estimators.runner import run_stream
from slamlens.eval import absolute_trajectory_error
from slamlens.eval.run_output import read_run_output
from slamlens.io.stream import Stream
from slamlens.lie import quat_to_rot

SMART = ["landmarks=smart"]


@pytest.fixture(scope="module")
def clean_replay(tmp_path_factory):
    return replay_stream(tmp_path_factory.mktemp("clean") / "stream", noise=False, exact_prior=True)


@pytest.fixture(scope="module")
def noisy_replay(tmp_path_factory):
    return replay_stream(tmp_path_factory.mktemp("noisy") / "stream", seed=3, noise=True)


@pytest.fixture(scope="module")
def mono_torus(tmp_path_factory):
    from slamlens.sim.torus import simulate_torus

    folder = tmp_path_factory.mktemp("torus") / "stream"
    simulate_torus(folder, seed=5, duration=4.0, progress=False)
    return folder


def _ate(run_dir):
    out = read_run_output(run_dir)
    assert out.info["status"] == "ok", out.info["message"]
    return absolute_trajectory_error(out.groundtruth.trajectory(), out.trajectory, "none"), out


def test_smart_ri_fls_recovers_a_noise_free_trajectory(clean_replay, tmp_path):
    # Same bound as every preset (test_estimators_presets_run.py: 1.5e-3 m, the IMU discretization through the
    # window); measured 3.6e-4 m (3.5e-4 m with anchored landmarks).
    result = run_stream(clean_replay, tmp_path / "run", "ri-fls", SMART, progress=False)
    assert result.failure == ""
    ate, out = _ate(tmp_path / "run")
    assert len(out.trajectory) == 61
    assert ate.translation_rmse_m < 1.5e-3, ate.translation_rmse_m
    assert ate.rotation_rmse_deg < 0.05
    assert np.all(np.isfinite(out.covariance.covariance))


def test_smart_ri_fls_is_accurate_on_a_noisy_stereo_replay(noisy_replay, tmp_path):
    # 1 px, ADIS16448, 3 s stereo replay (seed 3). Measured: 6.2 mm smart, 6.0 mm with anchored landmarks; the
    # bound is the one every smoother preset meets (test_estimators_presets_run.py), a factor ~5 above.
    result = run_stream(noisy_replay, tmp_path / "run", "ri-fls", SMART, progress=False)
    assert result.failure == ""
    ate, _ = _ate(tmp_path / "run")
    assert ate.translation_rmse_m < 0.03, ate.translation_rmse_m


def test_smart_ri_fls_runs_on_the_monocular_torus(mono_torus, tmp_path):
    # P2's torus, 4 s (~9 m), mono: measured 3.6 cm smart vs 4.2 cm anchored (seed 5). Bound 0.1 m as for the
    # other presets on this scene; a wrong projection or marginalization drifts by metres here.
    result = run_stream(mono_torus, tmp_path / "run", "ri-fls", SMART, progress=False)
    assert result.failure == ""
    ate, out = _ate(tmp_path / "run")
    assert ate.translation_rmse_m < 0.1, ate.translation_rmse_m
    assert np.all(np.isfinite(out.covariance.covariance))


def with_a_point_at_infinity(source, folder, landmark_id=10**9):
    """A copy of a stream in which one more landmark, infinitely far along the first left camera's optical axis,
    is seen (exactly, from the ground truth) in every frame where it is in the image: a track with zero parallax."""
    shutil.copytree(source, folder)
    stream = Stream.open(folder)
    cam = stream.calibration.cameras[0]
    camera, T_BC = cam.camera(), np.asarray(cam.T_BC)
    gt = stream.groundtruth_states
    direction = None
    extra = {}
    for frame, t_ns in enumerate(stream.frame_times_ns):
        k = int(np.searchsorted(gt.t_ns, t_ns))
        R_WC = quat_to_rot(gt.q_wxyz[k]) @ T_BC[:3, :3]
        direction = R_WC[:, 2] if direction is None else direction
        uv, ok = camera.project((R_WC.T @ direction)[None, :])
        if ok[0] and camera.in_image(uv[0]):
            extra[frame] = uv[0]
    assert len(extra) > 10
    lines = (folder / "observations.csv").read_text().splitlines(keepends=True)
    out, last = [lines[0]], None
    for row in lines[1:] + [None]:
        frame = None if row is None else int(row.split(",", 1)[0])
        if last is not None and frame != last and last in extra:
            u, v = extra[last]
            out.append(f"{last},{landmark_id},{u:.6f},{v:.6f},nan,nan\n")
        if row is not None:
            out.append(row)
        last = frame
    (folder / "observations.csv").write_text("".join(out))
    return folder, len(extra)


def test_a_zero_parallax_track_contributes_nothing(mono_torus, tmp_path):
    degenerate, frames_seen = with_a_point_at_infinity(mono_torus, tmp_path / "stream")
    a = run_stream(mono_torus, tmp_path / "plain", "ri-fls", SMART, progress=False)
    b = run_stream(degenerate, tmp_path / "degenerate", "ri-fls", SMART, progress=False)
    assert a.failure == "" and b.failure == ""
    plain, with_track = read_run_output(tmp_path / "plain"), read_run_output(tmp_path / "degenerate")
    # Never triangulated, so never a residual: the same arithmetic, the same estimates.
    np.testing.assert_array_equal(with_track.trajectory.p, plain.trajectory.p)
    np.testing.assert_array_equal(with_track.covariance.covariance, plain.covariance.covariance)
    assert frames_seen > 10


def test_unsupported_combinations_are_clear_errors(clean_replay, tmp_path):
    with pytest.raises(ValueError, match="landmarks=smart goes with marginalize=oldest or none"):
        run_stream(clean_replay, tmp_path / "x", "okvis", SMART, progress=False)
    with pytest.raises(ValueError, match="landmarks=smart does not support first-estimate Jacobians"):
        run_stream(clean_replay, tmp_path / "x", "ri-fls", SMART + ["fej=true"], progress=False)
