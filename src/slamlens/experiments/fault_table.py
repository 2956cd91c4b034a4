"""The fault table: every fault of ``slamlens.sim.faults.FAULTS`` through every preset on one short stream, each
run's outcome (status, the health reasons or the failure, ATE) against the unfaulted run of the same preset, and
the outcome class each fault must reach (``EXPECTED``).

Outcome classes:

- ``complete``: the run reaches the end of the stream (``ok`` or ``degraded``) within ``ATE_BOUND_FACTOR`` times
  the unfaulted run's ATE (plus ``ATE_BOUND_FLOOR_M``): the fault is routine (outliers, an IMU at the camera
  rate, dropped frames, a textureless stretch);
- ``flagged``: the run ends ``degraded`` or ``failed``: the fault makes the estimate untrustworthy and the
  estimator must say so (IMU gaps, a time jump, a large bias step, clipping, swapped axes, a gyro in deg/s);
- ``either``: any status, held to the rule below only (a small bias jump, which a filter estimating its biases
  may absorb);
- every run: never ``ok`` with an ATE more than ``MAX_OK_ATE_FACTOR`` times the unfaulted run's.

``python benchmarks/fault_table.py --out docs/`` writes the table as docs/reliability.md (and a CSV beside it);
tests/test_faults.py runs the same grid and asserts the classes.
"""

import time
from dataclasses import dataclass
from pathlib import Path

from slamlens.estimators.presets import PRESETS
from slamlens.estimators.runner import run_stream
from slamlens.eval import absolute_trajectory_error
from slamlens.io.run_output import COMPLETED, read_run_output
from slamlens.sim.euroc_replay import ReplayConfig, simulate_builtin_replay
from slamlens.sim.faults import FAULTS, inject

ATE_BOUND_FACTOR = 3.0
ATE_BOUND_FLOOR_M = 0.05
MAX_OK_ATE_FACTOR = 10.0
# The stream: EuRoC's stereo rig and IMU on the built-in flight, 1 px noise, EuRoC IMU noise.
STREAM_SECONDS = 5.0
LANDMARKS_PER_FRAME = 30
STREAM_SEED = 4

EXPECTED = {
    "outliers 2 %": "complete",
    "outliers 10 %": "complete",
    "outlier burst 50 % for 0.5 s": "complete",
    "IMU gap 0.5 s": "flagged",
    "IMU ends 1 s early": "flagged",
    "IMU at camera rate": "complete",
    "dropped frames 1 s": "complete",
    "time jump 0.5 s": "flagged",
    "textureless 1 s": "complete",
    "gyro+accel bias step": "flagged",
    "accel bias jump 0.3": "either",
    "IMU clipping 2 s": "flagged",
    "swapped accel x/z": "flagged",
    "gyro in deg/s": "flagged",
}


@dataclass
class Outcome:
    fault: str
    preset: str
    status: str
    reasons: tuple  # health reasons (degraded) or the failure message (failed)
    ate_m: float  # translation RMSE without alignment (the stream gives the start), nan without states
    clean_ate_m: float
    seconds: float

    @property
    def expected(self):
        return EXPECTED.get(self.fault, "complete")

    def problems(self):
        """What this outcome violates: empty when it meets its fault's class."""
        out = []
        if self.status == "ok" and self.ate_m > MAX_OK_ATE_FACTOR * self.clean_ate_m:
            out.append(f"ends ok with ATE {self.ate_m:.3f} m > {MAX_OK_ATE_FACTOR:g} x the unfaulted "
                       f"{self.clean_ate_m:.3f} m")  # fmt: skip
        if self.expected == "complete":
            if self.status not in COMPLETED:
                out.append(f"did not complete: {self.status} ({'; '.join(self.reasons)})")
            elif not self.ate_m <= self.bound_m:
                out.append(f"ATE {self.ate_m:.3f} m above its bound {self.bound_m:.3f} m")
        elif self.expected == "flagged" and self.status == "ok":
            out.append("ends ok: the fault went unnoticed")
        return out

    @property
    def bound_m(self):
        return ATE_BOUND_FACTOR * self.clean_ate_m + ATE_BOUND_FLOOR_M


def make_base_stream(folder, seed=STREAM_SEED, duration=STREAM_SECONDS, landmarks=LANDMARKS_PER_FRAME):
    config = ReplayConfig(target_per_frame=landmarks)
    simulate_builtin_replay(folder, seed=seed, duration=duration, config=config, progress=False)
    return Path(folder)


def _outcome(fault, preset, run_dir, clean_ate, seconds):
    run = read_run_output(run_dir)
    info = run.info
    if info["status"] == "failed":
        reasons = (info["message"],)
    else:
        reasons = tuple(s["detail"] for s in (info.get("health") or {}).get("stretches", []))
    ate = float("nan")
    if run.states is not None and len(run.states) > 1:
        ate = absolute_trajectory_error(run.groundtruth.trajectory(), run.trajectory, "none").translation_rmse_m
    return Outcome(fault, preset, info["status"], reasons, ate, clean_ate, seconds)


def run_grid(work, faults=tuple(FAULTS), presets=tuple(PRESETS), progress=None):
    """Run the grid under the folder ``work`` (streams and runs); returns the Outcomes, the unfaulted ones with
    fault ``"none"``. ``progress(text)`` is called before each run."""
    work = Path(work)
    base = make_base_stream(work / "streams" / "none")
    streams = {"none": base}
    for fault in faults:
        streams[fault] = inject(base, work / "streams" / _slug(fault), fault)
    outcomes, clean = [], {}
    for fault, stream in streams.items():
        for preset in presets:
            if progress:
                progress(f"{fault} / {preset}")
            run_dir = work / "runs" / _slug(fault) / preset
            start = time.process_time()
            run_stream(stream, run_dir, preset, progress=False)
            seconds = time.process_time() - start
            outcome = _outcome(fault, preset, run_dir, clean.get(preset, float("nan")), seconds)
            if fault == "none":
                clean[preset] = outcome.ate_m
                outcome.clean_ate_m = outcome.ate_m
            outcomes.append(outcome)
    return outcomes


def _slug(name):
    return "".join(c if c.isalnum() else "_" for c in name).strip("_")


def cell(outcome):
    """One table cell: the status, the ATE, and the first reason (shortened)."""
    ate = "" if outcome.ate_m != outcome.ate_m else f" {outcome.ate_m:.2f} m"
    text = f"{outcome.status}{ate}"
    if outcome.reasons and outcome.status != "ok":
        reason = outcome.reasons[0]
        kind = reason.split(":", 1)[0] if outcome.status == "degraded" else _failure_kind(reason)
        text += f" ({kind})"
    if outcome.problems():
        text += " **!**"
    return text


def _failure_kind(message):
    """The reason of an EstimatorFailure message 'frame N (t = ... s): reason', cut at its first clause."""
    reason = message.split("): ", 1)[-1]
    return reason.split(":")[0].split(";")[0][:60]
