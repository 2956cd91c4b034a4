"""Re-anchoring inverse-depth landmarks (setting ``reanchor``, engine_reanchor.cpp): a landmark still observed
when its anchor state leaves the smoother's horizon moves to the oldest staying state observing it instead of
being marginalized with the anchor. Here: the landmarks really outlive their anchors (more of them in the window
than without). That the change of variables is exact (a noise-free trajectory is still recovered) and P2's
monocular torus stays accurate is tested with the presets, whose default it is (test_estimators_presets_run.py)."""

import numpy as np

from slamlens import _core
from slamlens.estimators.presets import resolve
from slamlens.estimators.runner import _engine_start, _imu_rows, _observations, engine_settings
from slamlens.io.stream import Stream

REANCHOR = ["reanchor=true"]  # the fls presets' default, spelled out
PLAIN = ["reanchor=false"]


def landmarks_in_window(stream_dir, preset, overrides):
    """The engine's landmark count after every frame."""
    stream = Stream.open(stream_dir)
    engine = _core.estimators.Engine(engine_settings(resolve(preset, overrides), stream.calibration))
    counts = []
    for frame in stream.frames():
        imu, obs = _imu_rows(stream, frame), _observations(frame)
        if frame.index == 0:
            s = _engine_start(stream, frame)
            result = engine.initialize(frame.t, s.R, s.v, s.p, s.bias, s.covariance, imu, *obs)
        else:
            result = engine.process_frame(frame.t, imu, *obs)
        counts.append(result.landmarks_in_window)
    return np.array(counts)


def test_reanchored_landmarks_outlive_their_anchors(clean_replay):
    plain = landmarks_in_window(clean_replay, "ri-fls", PLAIN)
    kept = landmarks_in_window(clean_replay, "ri-fls", REANCHOR)
    # Identical until the first anchor leaves the 1 s horizon; afterwards the re-anchored tracks stay.
    first = int(np.argmax(kept != plain))
    assert first > 0 and np.array_equal(kept[:first], plain[:first])
    # Measured: at the first departure of anchors the plain engine keeps 59 landmarks, the re-anchoring one 117
    # (those seen by a staying state); they go one step later, with their new anchor, and later departures
    # repeat this: 2.4 more landmarks per frame on average from then on.
    assert kept[first] - plain[first] > 30, (kept[first], plain[first])
    assert (kept - plain)[first:].mean() > 1.0, (kept - plain)[first:].mean()
