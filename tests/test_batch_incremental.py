"""batch's incremental per-frame step (solve/incremental_solver.hpp, docs/batch.md) against the full step.

relinearize_threshold = 0 takes the full Gauss-Newton step of Solver at every frame (every residual linearized
again, the whole system refactorized). A threshold far below any offset relinearizes every residual through the
incremental solver: its kept system, updated term by term and refactorized from the first changed panel, must
then be the same system at every frame (the per-frame covariances are its inverse, so they show it). With
iSAM2's threshold (batch's default) residuals keep older linearization points; the final solve still converges
to the same smoothed trajectory.
"""

import numpy as np
import pytest

from slamlens.estimators.presets import preset_settings
from slamlens.estimators.runner import run_stream
from slamlens.io.run_output import read_run_output


@pytest.fixture(scope="module")
def torus(tmp_path_factory):
    """P2's monocular torus, 8 s: long enough for tracks of 30+ frames, gated views and re-preintegrations."""
    from slamlens.sim.torus import simulate_torus

    folder = tmp_path_factory.mktemp("torus") / "stream"
    simulate_torus(folder, seed=2, duration=8.0, progress=False)
    return folder


def _run(stream, out, threshold, *overrides):
    result = run_stream(stream, out, "batch", [f"relinearize_threshold={threshold:g}", *overrides], progress=False)
    assert result.failure == ""
    return read_run_output(out)


@pytest.fixture(scope="module")
def full_step(torus, tmp_path_factory):
    return _run(torus, tmp_path_factory.mktemp("full"), 0.0)


def test_relinearizing_every_residual_incrementally_is_the_full_step(torus, full_step, tmp_path):
    incremental = _run(torus, tmp_path / "incremental", 1e-300)
    full_cov, inc_cov = full_step.covariance.covariance, incremental.covariance.covariance
    # A term left out, added twice or in the wrong block, or a stale panel of the factor, changes these by far
    # more than the round-off of summing in another order (measured 5e-8 of the largest entry over 20 s).
    assert np.abs(inc_cov - full_cov).max() <= 1e-6 * np.abs(full_cov).max()
    np.testing.assert_allclose(incremental.states.p, full_step.states.p, atol=1e-9)
    np.testing.assert_allclose(incremental.states.v, full_step.states.v, atol=1e-9)


def test_the_default_threshold_smooths_to_the_same_trajectory(torus, full_step, tmp_path):
    threshold = preset_settings("batch").relinearize_threshold
    assert threshold > 0.0  # the preset runs the incremental step
    incremental = _run(torus, tmp_path / "incremental", threshold)
    # The final solve (GN until converged on everything) starts from other per-frame estimates and ends at the
    # same minimum: mm-level position agreement on a trajectory of metres.
    assert np.abs(incremental.states.p - full_step.states.p).max() < 5e-3
    # The per-frame covariances are those of older linearization points: close, not equal.
    full_cov, inc_cov = full_step.covariance.covariance, incremental.covariance.covariance
    assert np.abs(inc_cov - full_cov).max() <= 0.2 * np.abs(full_cov).max()


def test_residuals_linearized_once_at_the_estimate_keep_the_gate_quiet(torus, full_step, tmp_path):
    # A threshold above any offset relinearizes no state: a state's residuals keep the linearization they got
    # when they entered, at the estimate of that moment (their residual moved to theta by first order); only a
    # landmark is relinearized, with all its views, when its Schur complement is rebuilt. Linearized at theta
    # instead (the variables' first values: a landmark's first triangulation, a state's IMU prediction) the
    # per-frame steps drift from the images and the gate rejects correct views: 313 against the full step's 49
    # on this stream, 49 at the estimate.
    frozen = _run(torus, tmp_path / "frozen", 1e6)
    rejected = frozen.info["health"]["landmarks_rejected"]
    assert rejected <= 1.5 * full_step.info["health"]["landmarks_rejected"]
    assert frozen.info["status"] == "ok"


def test_deferring_the_estimates_outside_the_frames_tail_changes_no_value(torus, tmp_path):
    # With defer_estimates (the preset's), the step before the chi-square gate writes only the estimates of what it
    # changed; the gate tests the newest views at them, and the re-solve linearizes at estimates written on demand
    # from the same solution. A gate or a linearization that read an estimate not yet written (the previous
    # frame's) would gate other views or linearize elsewhere, and the run would differ from one that writes every
    # estimate at every step by far more than round-off (the deferred back substitution corrects the rows before
    # the tail once, with the re-solve's correction, instead of twice: the same sum in another order).
    threshold = preset_settings("batch").relinearize_threshold
    deferred = _run(torus, tmp_path / "deferred", threshold, "defer_estimates=true")
    written = _run(torus, tmp_path / "written", threshold, "defer_estimates=false")
    assert written.info["health"]["landmarks_rejected"] > 0  # frames with a re-solve after the gate
    assert deferred.info["health"]["landmarks_rejected"] == written.info["health"]["landmarks_rejected"]
    np.testing.assert_allclose(deferred.states.p, written.states.p, rtol=0, atol=1e-10)
    np.testing.assert_allclose(deferred.states.v, written.states.v, rtol=0, atol=1e-10)
    cov, written_cov = deferred.covariance.covariance, written.covariance.covariance
    # Measured 2.5e-9 of the largest entry (the round-off of the linearization points, through the factor).
    assert np.abs(cov - written_cov).max() <= 1e-7 * np.abs(written_cov).max()
