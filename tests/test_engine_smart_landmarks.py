"""The engine's landmarks=smart policy (P2 "RI-FLS smart"): the ri-fls preset with smart residuals recovers a
noise-free trajectory, stays accurate with noise (stereo replay, P2's monocular torus), a track that cannot be
triangulated (zero parallax) contributes nothing -- the run is the same as without it -- instead of raising, and
the chi-square gate removes a wrong match."""

import itertools
import shutil

import numpy as np
import pytest

from estimator_streams import recount, run_ate
from slamlens.estimators.runner import run_stream
from slamlens.io.run_output import read_run_output
from slamlens.io.stream import Stream
from slamlens.lie import quat_to_rot

SMART = ["landmarks=smart"]


def test_smart_ri_fls_is_accurate_on_a_noisy_stereo_replay(noisy_replay, tmp_path):
    # 1 px, ADIS16448, 3 s stereo replay (seed 3). Measured: 6.2 mm smart, 6.0 mm with anchored landmarks; the
    # bound is the one every smoother preset meets (test_estimators_presets_run.py), a factor ~5 above.
    result = run_stream(noisy_replay, tmp_path / "run", "ri-fls", SMART, progress=False)
    assert result.failure == ""
    ate, _ = run_ate(tmp_path / "run")
    assert ate.translation_rmse_m < 0.03, ate.translation_rmse_m


def test_smart_ri_fls_runs_on_the_monocular_torus(mono_torus, tmp_path):
    # P2's torus, 4 s (~9 m), mono: measured 3.6 cm smart vs 4.2 cm anchored (seed 5). Bound 0.1 m as for the
    # other presets on this scene; a wrong projection or marginalization drifts by metres here.
    result = run_stream(mono_torus, tmp_path / "run", "ri-fls", SMART, progress=False)
    assert result.failure == ""
    ate, out = run_ate(tmp_path / "run")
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
            out.append(f"{last},{landmark_id},0,{u:.6f},{v:.6f}\n")
        if row is not None:
            out.append(row)
        last = frame
    (folder / "observations.csv").write_text("".join(out))
    return recount(folder), len(extra)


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
    with pytest.raises(ValueError, match="fej applies only with landmarks=state or msckf"):
        run_stream(clean_replay, tmp_path / "x", "ri-fls", SMART + ["fej=true"], progress=False)


def frame_results(stream_dir, overrides, frames):
    """The engine's FrameResults of the first `frames` frames (the counts run_stream does not write)."""
    from slamlens.estimators.runner import engine_for, step_engine

    stream = Stream.open(stream_dir)
    engine = engine_for(stream, "ri-fls", overrides)
    return [step_engine(engine, stream, frame)[0] for frame in itertools.islice(stream.frames(), frames)]


def with_an_outlier(source, folder, frame, shift_px=25.0):
    """A copy of a stream where, in `frame`, one landmark tracked over the three frames before is moved by
    shift_px in u (a wrong match)."""
    shutil.copytree(source, folder)
    lines = (folder / "observations.csv").read_text().splitlines(keepends=True)
    seen = {}
    for row in lines[1:]:
        f, lm = (int(x) for x in row.split(",", 2)[:2])
        seen.setdefault(lm, set()).add(f)
    landmark = min(lm for lm, frames in seen.items() if {frame - 3, frame - 2, frame - 1, frame} <= frames)
    for i, row in enumerate(lines[1:], start=1):
        f, lm, camera, u, rest = row.split(",", 4)
        if int(f) == frame and int(lm) == landmark and camera == "0":
            lines[i] = f"{f},{lm},{camera},{float(u) + shift_px:.6f},{rest}"
    (folder / "observations.csv").write_text("".join(lines))
    return folder


def test_the_chi_square_gate_rejects_a_wrong_match(mono_torus, tmp_path):
    frame = 20
    outlier = with_an_outlier(mono_torus, tmp_path / "stream", frame)
    n = frame + 1
    clean, gated = frame_results(mono_torus, SMART, n), frame_results(outlier, SMART, n)
    ungate = SMART + ["gating_chi2=1e9", "robust_loss=none"]  # neither the gate nor the loss: least squares
    clean_ungated, ungated = frame_results(mono_torus, ungate, n), frame_results(outlier, ungate, n)
    # The 25 px match extends a 3-frame track: triangulation still succeeds (the reprojection bound applies to new
    # tracks only), the update runs with it, and the gate on the new view (error >> 5.99) removes it.
    assert gated[frame].landmarks_rejected == clean[frame].landmarks_rejected + 1
    assert gated[frame].landmarks_used == clean[frame].landmarks_used - 1
    assert ungated[frame].landmarks_rejected == clean_ungated[frame].landmarks_rejected
    # Removed and re-solved, the estimate is close to that with the correct view (measured 0.35 mm apart; losing
    # one of 32 views costs that much); kept in plain least squares, the wrong view moves it by centimetres
    # (measured 3.8 cm; the default Huber loss alone bounds that to millimetres).
    gated_error = np.linalg.norm(gated[frame].p - clean[frame].p)
    ungated_error = np.linalg.norm(ungated[frame].p - clean_ungated[frame].p)
    assert gated_error < 2e-3, gated_error
    assert ungated_error > 1e-2, ungated_error
