"""Kept poses (setting ``kept_poses_s``, cpp/slamlens/estimators/running_cost_kept_poses.cpp): a state leaving
the fixed-lag smoother's horizon while it sees a landmark that a staying state also sees stays as its pose alone
(velocity and biases marginalized), with its views, so that the landmark keeps reprojections only. The
properties: the frames that leave are closed under shared landmarks, so no marginalization prior ever holds a
landmark while the bound does not bind; poses are kept at most ``kept_poses_s`` beyond the horizon; landmarks
outlive their first anchor's horizon; a kept state is a pose (no velocity, no biases). The accuracy is measured,
not asserted (results/benchmarks/fls_vs_gtsam/README.md: over 6 x 60 s torus streams, better on 5 of them)."""

import numpy as np
import pytest

from slamlens.estimators.runner import engine_for, step_engine
from slamlens.io.stream import Stream

HORIZON_STATES = 21  # 1 s horizon at 20 Hz, GTSAM's lag counted after the update: the states of 1 s + the newest


def per_frame(stream_dir, preset, overrides):
    """Per frame: states in the window, landmarks in the window and in dense priors; the final window's states."""
    stream = Stream.open(stream_dir)
    engine = engine_for(stream, preset, overrides)
    rows = [step_engine(engine, stream, frame)[0] for frame in stream.frames()]
    counts = {key: np.array([getattr(r, key) for r in rows])
              for key in ("states_in_window", "landmarks_in_window", "landmarks_in_priors")}  # fmt: skip
    return counts, engine.window_states()


@pytest.mark.parametrize("preset", ["fls", "ri-fls", "fej-fls"])
def test_unbounded_kept_poses_keep_every_landmark_out_of_priors(noisy_replay, preset):
    plain, _ = per_frame(noisy_replay, preset, [])
    kept, window = per_frame(noisy_replay, preset, ["kept_poses_s=1000"])
    assert plain["states_in_window"].max() <= HORIZON_STATES + 1, plain["states_in_window"].max()
    # The stereo replay's landmarks are tracked for seconds: the states that saw them stay as poses.
    assert kept["states_in_window"].max() > HORIZON_STATES + 10, kept["states_in_window"].max()
    # Every landmark a leaving frame sees leaves with it: no prior is dense over landmarks.
    assert kept["landmarks_in_priors"].max() == 0, kept["landmarks_in_priors"].max()
    # More landmarks stay in the window: their first anchor's departure no longer ends them.
    assert kept["landmarks_in_window"].mean() > plain["landmarks_in_window"].mean()
    # The kept states beyond the horizon are poses: no velocity, no biases (window_states reports zeros).
    frames = sorted(window, key=lambda s: s[0])
    old, newest = frames[: -HORIZON_STATES - 1], frames[-1]
    assert old, "no state kept beyond the horizon"
    for _frame, _t, _R, v, _p, bias in old:
        assert not np.any(v) and not np.any(bias)
    assert np.any(newest[3])


def test_the_bound_sends_the_oldest_kept_pose_out(noisy_replay):
    counts, _ = per_frame(noisy_replay, "fls", ["kept_poses_s=0.16"])
    assert counts["states_in_window"].max() == HORIZON_STATES + 1 + 3, counts["states_in_window"].max()


def test_a_bound_below_one_frame_keeps_nothing(noisy_replay):
    """Kept poses live at most kept_poses_s beyond the horizon: below one frame interval (50 ms) no state
    qualifies, and the run is the plain smoother's, state for state."""
    stream = Stream.open(noisy_replay)
    runs = {}
    for label, overrides in (("plain", []), ("short", ["kept_poses_s=0.01"])):
        engine = engine_for(stream, "fls", overrides)
        runs[label] = [step_engine(engine, stream, frame)[0] for frame in stream.frames()]
    np.testing.assert_array_equal([r.states_in_window for r in runs["short"]],
                                  [r.states_in_window for r in runs["plain"]])  # fmt: skip
    np.testing.assert_array_equal([r.p for r in runs["short"]], [r.p for r in runs["plain"]])
