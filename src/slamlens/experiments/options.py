"""What a ``slamlens reproduce`` invocation asks for: where, how many runs, how parallel, how big."""

from dataclasses import dataclass, field
from pathlib import Path

VISIONS = ("simulated", "images")
TRACKERS = ("klt", "brisk")


@dataclass
class Options:
    """Options shared by every experiment. ``None`` sizes mean "the experiment's default" (full, or its quick
    size with ``quick``); tests shrink them further through ``duration``, ``landmarks`` and ``sequences``."""

    out: Path
    runs: int | None = None  # Monte Carlo runs per (estimator, input)
    jobs: int | None = None  # parallel workers (processes backend); None = all cores
    quick: bool = False
    backend: str = "processes"  # processes | serial | dask (experiments.runner.BACKENDS)
    scheduler: str | None = None  # dask scheduler address; None with dask = a LocalCluster of ``jobs`` workers
    progress: bool = True
    duration: float | None = None  # seconds of each simulated stream
    landmarks: int | None = None  # target landmarks observed per frame
    sequences: list = field(default_factory=list)  # subset of EuRoC sequences (names or prefixes, e.g. V1_01)
    command: str | None = None  # recorded in the tables; default: this process's command line
    vision: str = "simulated"  # simulated feature observations, or "images" (rendered + front end; table1, table3)
    tracker: str = "klt"  # the front end on rendered images (vision="images")

    def __post_init__(self):
        if self.vision not in VISIONS:
            raise ValueError(f"--vision must be one of {', '.join(VISIONS)}, got {self.vision!r}")
        if self.tracker not in TRACKERS:
            raise ValueError(f"--tracker must be one of {', '.join(TRACKERS)}, got {self.tracker!r}")
        if self.vision == "images" and self.landmarks is not None:
            raise ValueError("--landmarks sets the simulated observations per frame; with --vision images the front "
                             "end finds its own features: leave --landmarks out")  # fmt: skip

    def sizes(self, full, quick):
        """An experiment's sizes: its ``quick`` or ``full`` defaults (dicts with any of runs, duration,
        landmarks, sequences, ...), overridden by the sizes these options give."""
        given = {"runs": self.runs, "duration": self.duration, "landmarks": self.landmarks,
                 "sequences": self.sequences or None}  # fmt: skip
        base = quick if self.quick else full
        return {k: given[k] if given.get(k) is not None else v for k, v in base.items()}
