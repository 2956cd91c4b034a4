"""Why the exact sliding-window filter is slow, and the opt-in approximation that avoids it (setting
``drop_shared_observations``, running_cost_drop_shared.cpp).

Marginalizing the oldest state of ``swf`` leaves a prior that is dense over every landmark that state saw and a
staying state still sees (P1 eq. 9); the landmarks in it leave the 3x3 Schur blocks, and with long tracks they are
nearly all of them. ``FrameResult.landmarks_in_priors`` counts them. With ``drop_shared_observations`` the leaving
state's views of those landmarks are removed instead of marginalized: no prior ever holds a landmark, at the price
of their information (a different estimator, never a preset's default)."""

import numpy as np
import pytest

from estimator_streams import run_ate
from slamlens.estimators.runner import engine_for, run_stream, step_engine
from slamlens.io.stream import Stream

DROP = ["drop_shared_observations=true"]


def frame_results(stream_dir, preset, overrides=()):
    stream = Stream.open(stream_dir)
    engine = engine_for(stream, preset, overrides)
    return [step_engine(engine, stream, frame)[0] for frame in stream.frames()]


def test_the_exact_swf_prior_holds_the_landmarks_a_marginalized_state_saw(clean_replay):
    counts = np.array([r.landmarks_in_priors for r in frame_results(clean_replay, "swf")])
    # No prior touches a landmark until the first state leaves the window of 10 (frame 10); from then on about
    # every landmark in the window is in the prior (measured: up to 65 with 60 tracked per frame).
    assert np.all(counts[:10] == 0)
    assert counts[10:].min() > 30, counts


# The first frame at which a state leaves: swf's window of 10, okvis' IMU window of 3, fls' 1 s horizon at 20 Hz.
@pytest.mark.parametrize("preset, first_marginalization", [("swf", 10), ("okvis", 3), ("fls", 21)])
def test_dropping_shared_views_keeps_every_prior_over_states(preset, first_marginalization, clean_replay):
    exact = frame_results(clean_replay, preset)
    dropped = frame_results(clean_replay, preset, DROP)
    assert all(r.landmarks_in_priors == 0 for r in dropped)
    # It acts only when a state leaves: until then the runs are identical.
    for a, b in zip(exact[:first_marginalization], dropped[:first_marginalization]):
        assert np.array_equal(a.p, b.p) and np.array_equal(a.covariance, b.covariance)


def test_dropping_shared_views_loses_accuracy_but_stays_a_working_estimator(clean_replay, tmp_path):
    # Noise-free 3 s replay: swf measured 4.8e-4 m exact, 1.7e-2 m with the views dropped (the staying states lose
    # the long-baseline views; on the 150-landmark MH_01 replay of benchmarks/presets_speed.py 0.0037 -> 0.14 m).
    # The bound catches a dropped residual left dangling or a landmark lost for good (metres, or a failed run).
    result = run_stream(clean_replay, tmp_path / "swf", "swf", DROP, progress=False)
    assert result.failure == ""
    ate, _ = run_ate(tmp_path / "swf")
    assert ate.translation_rmse_m < 0.05, ate.translation_rmse_m


def test_drop_shared_observations_needs_landmark_variables(clean_replay, tmp_path):
    with pytest.raises(ValueError, match="drop_shared_observations applies only with landmarks=state"):
        run_stream(clean_replay, tmp_path / "msckf", "msckf", DROP, progress=False)
