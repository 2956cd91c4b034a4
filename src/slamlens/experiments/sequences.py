"""The EuRoC ground truths the replay experiments fly: one per sequence in ``<shared data>/euroc/groundtruth``.

A sequence with a states CSV (velocity and IMU biases) uses it, else its TUM file. Names are shortened the way
the papers' tables print them ("V1_01_easy" -> "V1_01").
"""

import re
from dataclasses import dataclass
from pathlib import Path

from slamlens.datasets.paths import shared_data_dir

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
