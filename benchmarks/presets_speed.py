"""Per-frame time and accuracy of every estimator preset on one simulated stream, as ratios against msckf.

Simulates a built-in EuRoC-like stereo replay (20 Hz, ``--landmarks`` tracked landmarks per frame) into a temporary
folder, runs each preset on it with ``slamlens.estimators.runner.run_stream`` and prints, per preset, the median and
90th-percentile wall time per frame (the engine call, Python included: what ``run_stream`` records), the ATE
(position RMSE after no alignment: every preset starts from the same prior, so drift is not hidden) and the ratios
of the times to the msckf row, and the process CPU time per frame of the whole run (reading the stream and
writing the run folder included; less disturbed than wall time when other jobs share the cores). Single-threaded;
times are of this machine and run, never asserted anywhere.

Run: .venv/bin/python benchmarks/presets_speed.py [--duration 10] [--presets msckf,swf,...] [--max-frames N]
"""

import argparse
import sys
import tempfile
from pathlib import Path

from bench_common import run_preset, simulate_builtin  # first: pins numpy's BLAS to one thread

import numpy as np  # noqa: E402

from slamlens.estimators.presets import PRESETS  # noqa: E402


def format_table(rows):
    base = next((r for r in rows if r["preset"] == "msckf" and len(r["times"])), None)
    base_median = np.median(base["times"]) if base else float("nan")
    base_p90 = np.percentile(base["times"], 90) if base else float("nan")
    header = (f"{'preset':<10}{'frames':>7}{'median ms':>11}{'p90 ms':>9}{'x msckf':>9}{'p90 x':>8}{'cpu ms':>9}"
              f"{'ATE m':>9}  note")
    lines = [header, "-" * len(header)]
    for r in rows:
        t = r["times"]
        if len(t) == 0:
            lines.append(f"{r['preset']:<10}{0:>7}{'-':>11}{'-':>9}{'-':>9}{'-':>8}{'-':>9}{'-':>9}  {r['failure']}")
            continue
        median, p90 = 1e3 * np.median(t), 1e3 * np.percentile(t, 90)
        note = ("FAILED: " + r["failure"][:60]) if r["failure"] else ""
        lines.append(f"{r['preset']:<10}{len(t):>7}{median:>11.2f}{p90:>9.2f}{median / (1e3 * base_median):>9.1f}"
                     f"{p90 / (1e3 * base_p90):>8.1f}{1e3 * r['cpu'] / len(t):>9.2f}{r['ate']:>9.4f}  {note}")  # fmt: skip
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0, help="simulated seconds (default 10)")
    parser.add_argument("--presets", default=",".join(PRESETS), help="comma-separated presets (default: all)")
    parser.add_argument("--landmarks", type=int, default=150, help="tracked landmarks per frame (default 150)")
    parser.add_argument("--max-frames", type=int, help="stop every run after this many frames")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="setting override applied to every preset (repeatable)")  # fmt: skip
    parser.add_argument("--stream", help="use this existing stream folder instead of simulating one")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    presets = [p.strip() for p in args.presets.split(",") if p.strip()]
    unknown = [p for p in presets if p not in PRESETS]
    if unknown:
        parser.error(f"unknown preset(s) {', '.join(unknown)}: expected some of {', '.join(PRESETS)}")

    with tempfile.TemporaryDirectory(prefix="slamlens-presets-speed-") as tmp:
        stream_dir = Path(args.stream) if args.stream else Path(tmp) / "stream"
        if not args.stream:
            simulate_builtin(stream_dir, args.duration, args.landmarks, args.seed)
        rows = []
        for preset in presets:
            run = run_preset(stream_dir, Path(tmp) / preset, preset, args.set, args.max_frames)
            rows.append({"preset": preset, "times": run.wall_seconds, "ate": run.ate_m, "failure": run.failure,
                         "cpu": run.run_cpu})  # fmt: skip
            print(f"  {preset}: {len(run.wall_seconds)} frames in {run.run_wall:.1f} s", file=sys.stderr, flush=True)
    print(f"stream: {'given ' + str(args.stream) if args.stream else 'builtin euroc-replay'}, "
          f"{args.duration:g} s, {args.landmarks} landmarks/frame, stereo 20 Hz; overrides {args.set or 'none'}")
    print(format_table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
