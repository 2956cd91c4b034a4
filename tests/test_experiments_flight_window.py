"""The flight of a replayed sequence (table3's full size): the stretch between the stand-stills on the floor."""

import numpy as np
import pytest

from slamlens.experiments.sequences import euroc_sequences, flight_window, still_intervals
from slamlens.io.tum import Trajectory, write_tum


def _trajectory(tmp_path, pieces, rate=100.0):
    """A TUM file of a platform that stands or moves at 1 m/s along x, piece by piece: [(seconds, moving)]."""
    t, x = [0.0], [0.0]
    for seconds, moving in pieces:
        for _ in range(int(round(seconds * rate))):
            t.append(t[-1] + 1.0 / rate)
            x.append(x[-1] + (1.0 / rate if moving else 0.0))
    p = np.column_stack([x, np.zeros(len(x)), np.ones(len(x))])
    q = np.tile([1.0, 0.0, 0.0, 0.0], (len(x), 1))
    path = tmp_path / "gt.txt"
    write_tum(path, Trajectory(np.asarray(t) + 100.0, p, q))
    return path


def test_flight_window_is_between_the_stand_stills(tmp_path):
    # 5 s on the floor, 15 s of flight with a 1 s slow hover in the middle (not a stand-still: shorter than
    # MIN_STAND_STILL_S), 5 s on the floor after landing.
    path = _trajectory(tmp_path, [(5, False), (7, True), (1, False), (7, True), (5, False)])
    start, duration = flight_window(path)
    # A 1 s window that starts 0.02 s before take-off has moved 2 cm: the window edges are within 0.05 s.
    assert start == pytest.approx(5.0, abs=0.05)
    assert start + duration == pytest.approx(20.0, abs=0.05)


def test_still_intervals_merge_overlapping_windows():
    t = np.arange(0, 10, 0.01)
    p = np.zeros((len(t), 3))
    p[t >= 4, 0] = t[t >= 4] - 4  # still until 4 s, then 1 m/s
    intervals = still_intervals(t, p)
    assert len(intervals) == 1
    assert intervals[0][0] == 0.0 and intervals[0][1] == pytest.approx(4.0, abs=0.05)


def test_a_trajectory_that_never_flies_is_refused(tmp_path):
    path = _trajectory(tmp_path, [(10, False)])
    with pytest.raises(ValueError, match="no flight"):
        flight_window(path)


def test_machine_hall_01_flies_after_its_stand_still_on_the_floor(data_dir):
    """MH_01: shaken by hand for ~18 s, then on the floor until ~44 s (measured from its ground truth)."""
    mh01 = next(s for s in euroc_sequences(data_dir) if s.name == "MH_01_easy")
    start, duration = flight_window(mh01.groundtruth)
    assert 40.0 < start < 47.0
    assert start + duration > 170.0  # no stand-still of 2 s after it (the ground truth ends soon after landing)
