"""The fault table of docs/reliability.md: every fault of slamlens.sim.faults through every preset on a 6 s
built-in stereo replay (40 landmarks per frame), each outcome (status, ATE, reason) and whether it meets its
fault's outcome class (slamlens.experiments.fault_table).

    python benchmarks/fault_table.py --out docs/

writes docs/reliability.md (the table, with the outcome classes explained) and docs/reliability.csv. About
two minutes of CPU on one core.
"""

import argparse
import sys
import tempfile
from pathlib import Path

import bench_common  # noqa: F401  (one BLAS thread)
from tqdm import tqdm

from slamlens.estimators.presets import PRESETS
from slamlens.experiments.fault_table import (ATE_BOUND_FACTOR, ATE_BOUND_FLOOR_M, EXPECTED, LANDMARKS_PER_FRAME,
                                              MAX_OK_ATE_FACTOR, STREAM_SECONDS, cell, run_grid)  # fmt: skip
from slamlens.io.tables import csv_text, markdown_table, write_text
from slamlens.sim.faults import FAULTS
from slamlens.version import git_commit

INTRO = """# Reliability: faults x presets

What each preset does with the faults real sensors and front ends produce, on a {seconds:g} s built-in stereo
replay ({landmarks} landmarks per frame, EuRoC's rig and IMU noise; `slamlens.sim.faults` edits the stream).
Each cell is the run's status, its ATE (no alignment: the stream gives the start) and, for a run that is not
`ok`, the first reason its self-assessment gave (`slamlens.estimators.health`) or the failure.

Outcome classes (the column "expected"): **complete** -- the run reaches the end (`ok` or `degraded`) within
{factor:g} x the unfaulted ATE + {floor:g} m; **flagged** -- it ends `degraded` or `failed`, so nobody takes the
estimate for good; **either** -- any status, held to the next rule only. Every run: never `ok` with an ATE
above {ok_factor:g} x the unfaulted run's. A cell marked **!** misses its class (tests/test_faults.py asserts the same classes).

How the presets handle them:

- **Self-assessment** (`slamlens.estimators.health`, from the engine's per-frame `FrameResult`): over a window
  of 20 frames, the whitened chi-square of the frames' visual terms after the update against its 99.99 %
  chi-square bound, the share of observations the chi-square gate rejected (> 20 %), an IMU stretch of more
  than 0.1 s without a sample, a frame without usable landmarks whose position sigma exceeds 0.5 m, and an IMU
  axis holding one nonzero reading for 10 samples in a row (a clipped sensor; a noisy one never repeats itself
  that long: V1_01's longest run of equal readings is 4 samples). A run with any flagged frame ends `degraded`;
  `run.json` lists the flagged stretches, `health.csv` every frame.
- **Outliers**: a track becomes a landmark variable only with views from two window frames
  (`min_landmark_frames`; one stereo match triangulates a wrong match as well as a right one), and starts again
  from its newest view when its views disagree; Huber at 3 sigma bounds an outlier's pull on the step, the
  chi-square gate (on the raw squared norm) removes it, and a landmark the remaining views no longer determine is
  dropped and counted (`health.csv` column `undetermined`), never fatal. A track whose views fit no point in
  front of the cameras, in the depth range and the triangulation's pixel gate is not used, and counted
  (`refused`).
- **IMU gaps and odd rates**: a stretch without samples is integrated from its bracketing samples in pieces of
  at most 20 ms (every interval in at least three), so its covariance is positive definite and grows with the
  gap; the gap is named in the run's health.
- **Lost**: 50 frames in a row without a usable landmark (`max_frames_without_landmarks`) end the run `failed`.
  A frame that uses a landmark or two but refuses nine times as many new tracks counts as one without: a diverged
  estimate keeps fitting a few points while every other track disagrees with its poses. A hover or a stand-still
  far from any surface, where most of a frame's tracks fall short of the triangulation's parallax only
  (`health.csv` column `low_parallax`), is not lost: the IMU bridges it, judged by its covariance.

Regenerate: `python benchmarks/fault_table.py --out docs/` (commit {commit}).

"""


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs", help="folder for reliability.md and reliability.csv")
    parser.add_argument("--work", default=None, help="folder for the streams and runs (default: a temporary one)")
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    presets = list(PRESETS)
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(args.work) if args.work else Path(tmp)
        bar = tqdm(total=(len(FAULTS) + 1) * len(presets), unit="run", disable=args.no_progress)

        def step(text):
            bar.set_description(text[:40])
            bar.update(1)

        outcomes = run_grid(work, progress=step)
        bar.close()
    by = {(o.fault, o.preset): o for o in outcomes}
    rows = [["none (unfaulted)", "-", *[cell(by["none", p]) for p in presets]]]
    rows += [[fault, EXPECTED[fault], *[cell(by[fault, p]) for p in presets]] for fault in FAULTS]
    header = ["fault", "expected", *presets]
    missed = [o for o in outcomes if o.problems()]
    summary = (f"\n{len(outcomes) - len(missed)} of {len(outcomes)} runs meet their class."
               + "".join(f"\n- {o.fault} / {o.preset}: {'; '.join(o.problems())}" for o in missed) + "\n")
    intro = INTRO.format(seconds=STREAM_SECONDS, landmarks=LANDMARKS_PER_FRAME, factor=ATE_BOUND_FACTOR,
                         floor=ATE_BOUND_FLOOR_M, ok_factor=MAX_OK_ATE_FACTOR, commit=git_commit())  # fmt: skip
    out = Path(args.out)
    write_text(out / "reliability.md", intro + markdown_table(header, rows) + summary)
    csv_rows = [[o.fault, o.preset, o.status, f"{o.ate_m:.4f}", f"{o.clean_ate_m:.4f}", o.expected,
                 " | ".join(o.problems()), " | ".join(o.reasons)] for o in outcomes]  # fmt: skip
    write_text(out / "reliability.csv", csv_text(["fault", "preset", "status", "ate_m", "clean_ate_m", "expected",
                                                 "problems", "reasons"], csv_rows))  # fmt: skip
    print(f"wrote {out / 'reliability.md'}: {summary.strip().splitlines()[0]}")
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
