"""Delayed marginalization (setting ``delayed_marginalization``, running_cost_delayed_marginalization.cpp): a
leaving state whose prior would be dense over landmarks that stay (the fixed-lag smoothers' re-anchored ones)
stays one more frame with its residuals frozen at their linearization, and leaves with those landmarks. The
property: the landmarks never enter a dense prior (the start-up cohort of a stereo replay does without it), and
the estimate and its covariance are those of marginalizing at once, to round-off."""

import numpy as np
import pytest

from slamlens.estimators.runner import engine_for, step_engine
from slamlens.io.stream import Stream

AT_ONCE = ["delayed_marginalization=false"]


def per_frame(stream_dir, preset, overrides):
    """Per frame: landmarks in dense priors, landmarks in the window, position, covariance (15 x 15)."""
    stream = Stream.open(stream_dir)
    engine = engine_for(stream, preset, overrides)
    rows = [step_engine(engine, stream, frame)[0] for frame in stream.frames()]
    return (np.array([r.landmarks_in_priors for r in rows]), np.array([r.landmarks_in_window for r in rows]),
            np.array([r.p for r in rows]), np.array([r.covariance for r in rows]))  # fmt: skip


@pytest.mark.parametrize("preset", ["fls", "ri-fls", "fej-fls"])
def test_delayed_marginalization_keeps_landmarks_out_of_dense_priors_with_the_same_estimate(noisy_replay, preset):
    dense_delayed, kept_delayed, p_delayed, cov_delayed = per_frame(noisy_replay, preset, [])
    dense_at_once, kept_at_once, p_at_once, cov_at_once = per_frame(noisy_replay, preset, AT_ONCE)
    # Marginalized at once, the first state's departure puts every landmark still tracked since frame 0 into
    # its prior (measured: 57 of the 60); delayed, at most the few a departure leaves below the cost model's
    # threshold (3 unknowns each against the state's 15: at most 5; measured 5) or a delayed state's
    # landmarks that outlive the next departure.
    assert dense_at_once.max() > 30, dense_at_once.max()
    assert dense_delayed.max() <= 10, dense_delayed.max()
    # The same landmarks, the same estimate: a linear elimination done a frame later, at the same linearization
    # point (measured: positions within 1.5e-8 m, standard deviations within 4.2e-7 relative).
    np.testing.assert_array_equal(kept_delayed, kept_at_once)
    assert np.abs(p_delayed - p_at_once).max() < 1e-6, np.abs(p_delayed - p_at_once).max()
    sd_delayed = np.sqrt(np.einsum("kii->ki", cov_delayed))
    sd_at_once = np.sqrt(np.einsum("kii->ki", cov_at_once))
    assert np.abs(sd_delayed / sd_at_once - 1.0).max() < 1e-5, np.abs(sd_delayed / sd_at_once - 1.0).max()
