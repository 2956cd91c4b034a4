"""Re-anchoring inverse-depth landmarks (setting ``reanchor``, running_cost_reanchor.cpp): a landmark still observed
when its anchor state leaves the smoother's horizon moves to the oldest staying state observing it instead of
being marginalized with the anchor. Here: the landmarks really outlive their anchors (more of them in the window
than without). That the change of variables is exact (a noise-free trajectory is still recovered) and P2's
monocular torus stays accurate is tested with the presets, whose default it is (test_estimators_presets_run.py)."""

import numpy as np

from slamlens.estimators.runner import engine_for, step_engine
from slamlens.io.stream import Stream

REANCHOR = ["reanchor=true"]  # the fls presets' default, spelled out
PLAIN = ["reanchor=false"]


def landmarks_in_window(stream_dir, preset, overrides):
    """The engine's landmark count after every frame."""
    stream = Stream.open(stream_dir)
    engine = engine_for(stream, preset, overrides)
    counts = [step_engine(engine, stream, frame)[0].landmarks_in_window for frame in stream.frames()]
    return np.array(counts)


def test_reanchored_landmarks_outlive_their_anchors(clean_replay):
    plain = landmarks_in_window(clean_replay, "ri-fls", PLAIN)
    kept = landmarks_in_window(clean_replay, "ri-fls", REANCHOR)
    # Identical until the first anchor leaves the 1 s horizon; afterwards the re-anchored tracks stay.
    first = int(np.argmax(kept != plain))
    assert first > 0 and np.array_equal(kept[:first], plain[:first])
    # Measured (horizon_after_update, the presets' default): at the first departure of anchors the plain engine
    # keeps 60 landmarks, the re-anchoring one 118 (those seen by a staying state); they go one step later, with
    # their new anchor, and later departures repeat this: 2.4 more landmarks per frame on average from then on.
    assert kept[first] - plain[first] > 30, (kept[first], plain[first])
    assert (kept - plain)[first:].mean() > 1.0, (kept - plain)[first:].mean()
