"""The EuRoC ground truths the replay experiments fly: one per sequence in ``<shared data>/euroc/groundtruth``.

A sequence with a states CSV (velocity and IMU biases) uses it, else its TUM file. Names are shortened the way
the papers' tables print them ("V1_01_easy" -> "V1_01").
"""

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slamlens.datasets.paths import shared_data_dir
from slamlens.io.states import read_groundtruth

# V1_01_easy's complete real IMU stream (data/README.md) and the ground truth that lines up with it.
REAL_IMU_SEQUENCE = "V1_01_easy"
REAL_IMU_FILE = Path("euroc", "V1_01_easy_head", "mav0", "imu0", "data.csv")


@dataclass(frozen=True)
class Sequence:
    name: str  # e.g. "V1_01_easy"
    groundtruth: Path

    @property
    def short(self):
        """The papers' name: "V1_01" (P1 writes MH01 in its table; the published CSV spells MH_01)."""
        return "_".join(self.name.split("_")[:2])


def _sequence_name(path):
    return re.sub(r"(_\d+hz)?_states$", "", path.stem)


def euroc_sequences(data_dir=None):
    """Every sequence with a ground truth, sorted by name; states CSVs preferred over TUM files."""
    folder = Path(data_dir or shared_data_dir()) / "euroc" / "groundtruth"
    chosen = {}
    for path in sorted(folder.glob("*.txt")) + sorted(folder.glob("*_states.csv")):
        chosen[_sequence_name(path)] = path  # the states CSV, globbed last, wins
    if not chosen:
        raise FileNotFoundError(f"no ground truth (*.txt, *_states.csv) in {folder}")
    return [Sequence(name, chosen[name]) for name in sorted(chosen)]


def select(sequences, wanted):
    """The sequences whose name starts with one of ``wanted`` (all when ``wanted`` is empty)."""
    if not wanted:
        return list(sequences)
    picked = [s for s in sequences if any(s.name.startswith(w) for w in wanted)]
    unknown = [w for w in wanted if not any(s.name.startswith(w) for s in sequences)]
    if unknown:
        raise ValueError(f"no ground truth for sequence(s) {', '.join(unknown)}; available: "
                         f"{', '.join(s.name for s in sequences)}")  # fmt: skip
    return picked


def real_imu_file(data_dir=None):
    return Path(data_dir or shared_data_dir()) / REAL_IMU_FILE


# A platform whose position moves less than STILL_DISPLACEMENT_M over STILL_WINDOW_S stands still (EuRoC: the MAV
# on the floor before take-off and after landing; a monocular VIO sees no parallax there).
STILL_WINDOW_S = 1.0
STILL_DISPLACEMENT_M = 0.02
# Shorter still intervals are the turning points of the hand-shaking or a slow hover: the vision still works there.
MIN_STAND_STILL_S = 2.0


def still_intervals(t, p, window=STILL_WINDOW_S, displacement=STILL_DISPLACEMENT_M):
    """[(begin, end)] seconds during which ``p`` (at times ``t``) stays within ``displacement`` over every
    ``window``-long stretch: the windows that start at t_i and end at t_i + window, merged."""
    t, p = np.asarray(t, float), np.asarray(p, float)
    j = np.searchsorted(t, t + window)
    valid = j < len(t)
    still = np.zeros(len(t), bool)
    still[valid] = np.linalg.norm(p[j[valid]] - p[valid], axis=1) < displacement
    intervals, k = [], 0
    while k < len(t):
        if not still[k]:
            k += 1
            continue
        first = k
        while k + 1 < len(t) and still[k + 1]:
            k += 1
        intervals.append((float(t[first]), float(t[k] + window)))
        k += 1
    return intervals


def flight_window(groundtruth_file):
    """(start, duration) in seconds after the ground truth's first pose: from the end of the last stand-still
    (at least MIN_STAND_STILL_S) that begins in the first half of the sequence to the beginning of the first one in the second half (or the
    end). EuRoC's Machine Hall sequences are shaken by hand, then put on the floor for 10-20 s before take-off;
    the Vicon Room ones stand 3-4 s before take-off; all end standing after landing."""
    states = read_groundtruth(groundtruth_file)
    t = (states.t_ns - states.t_ns[0]) * 1e-9
    half = 0.5 * t[-1]
    start, end = 0.0, float(t[-1])
    stand_stills = [(b, f) for b, f in still_intervals(t, states.p) if f - b >= MIN_STAND_STILL_S]
    for begin, finish in stand_stills:
        if begin < half:
            start = finish
        elif finish > half:
            end = min(end, begin)
            break
    if end - start < 1.0:
        raise ValueError(f"{groundtruth_file}: no flight between stand-stills (moving {start:.1f}-{end:.1f} s)")
    return start, end - start


def rest_before_takeoff(groundtruth_file):
    """Seconds after the first pose at which the last stand-still before take-off begins (the one the flight
    window starts after): where a rendered image stream starts, so static initialization sees the vehicle at
    rest (EuRoC's Machine Hall sequences are shaken by hand first). 0 when the sequence starts standing."""
    states = read_groundtruth(groundtruth_file)
    t = (states.t_ns - states.t_ns[0]) * 1e-9
    rests = [b for b, f in still_intervals(t, states.p) if f - b >= MIN_STAND_STILL_S and b < 0.5 * t[-1]]
    return float(rests[-1]) if rests else 0.0
