"""``slamlens reproduce EXPERIMENT --out DIR``: the papers' tables and figures (Markdown + CSV + PNG), with the
published numbers beside ours and the command, version and seeds that made them.

Runs go in parallel over ``--jobs`` local processes (or on a Dask cluster with ``--backend dask``), each
finished run is cached under DIR, and an interrupted reproduction resumes where it stopped. ``--quick`` makes
each experiment a one-minute smoke test (few runs, short streams, fewer landmarks, a subset of the inputs).
"""

import argparse
import shlex
from pathlib import Path

from slamlens.experiments.registry import EXPERIMENTS
from slamlens.experiments.runner import BACKENDS


def register(subparsers):
    lines = "\n".join(f"  {name:<7} {text}" for name, (_, text) in EXPERIMENTS.items())
    p = subparsers.add_parser("reproduce", help="reproduce P1 Table I / Fig. 1 and P2 Tables 2-3 / Figs. 2-4",
                              description=f"experiments:\n{lines}\n  all     table1, table2 and table3",
                              formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    p.add_argument("experiment", choices=[*EXPERIMENTS, "all"], metavar="EXPERIMENT",
                   help=f"one of {', '.join(EXPERIMENTS)}, all")  # fmt: skip
    p.add_argument("--out", required=True, help="output folder (tables, figures, and the cached streams and runs)")
    p.add_argument("--runs", type=int, default=None, help="runs per estimator and input (default: the paper's)")
    p.add_argument("--jobs", type=int, default=None, help="parallel runs (default: all cores)")
    p.add_argument("--quick", action="store_true", help="a small version of each experiment (about a minute)")
    p.add_argument("--backend", default="processes", choices=BACKENDS,
                   help="where runs execute: local processes (default), this process, or a Dask cluster")  # fmt: skip
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="Dask scheduler address (default with --backend dask: a local cluster of --jobs workers)")
    p.add_argument("--duration", type=float, default=None, help="seconds of each simulated stream")
    p.add_argument("--landmarks", type=int, default=None, help="target landmarks observed per frame")
    p.add_argument("--sequences", nargs="+", default=[], metavar="SEQ",
                   help="EuRoC sequences to replay (names or prefixes, e.g. V1_01 MH_01; default: all, or the "
                        "quick subset)")  # fmt: skip
    p.add_argument("--vision", choices=("simulated", "images"), default="simulated",
                   help="table1, table3: simulated feature observations (default), or images rendered along each "
                        "trajectory and run through the front end (docs/rendered-replay.md)")  # fmt: skip
    p.add_argument("--tracker", choices=("klt", "brisk"), default=None,
                   help="front end for --vision images (default: klt)")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=run)


def command(args):
    """The command line that makes these tables again (the parsed options, spelled out; not --no-progress)."""
    words = ["slamlens", "reproduce", args.experiment, "--out", str(args.out)]
    for name in ("runs", "jobs", "backend", "scheduler", "duration", "landmarks"):
        value = getattr(args, name)
        if value is not None and not (name == "backend" and value == "processes"):
            words += [f"--{name}", str(value)]
    if args.sequences:
        words += ["--sequences", *args.sequences]
    if getattr(args, "vision", "simulated") != "simulated":
        words += ["--vision", args.vision, "--tracker", args.tracker]
    if args.quick:
        words.append("--quick")
    return shlex.join(words)


def check_run_counts(args):
    """The options ``reproduce`` and ``compare`` share: counts of at least 1 and a positive duration."""
    for name in ("runs", "jobs", "landmarks", "batch_runs"):
        value = getattr(args, name, None)
        if value is not None and value < 1:
            raise ValueError(f"--{name.replace('_', '-')} must be at least 1, got {value}")
    if args.duration is not None and not args.duration > 0:
        raise ValueError(f"--duration must be positive, got {args.duration}")


def run(args):
    from slamlens.experiments.options import Options
    from slamlens.experiments.registry import reproduce

    check_run_counts(args)
    if args.tracker is not None and args.vision != "images":
        raise ValueError("--tracker picks the front end of --vision images; the simulated observations have none")
    args.tracker = args.tracker or Options.tracker  # the default front end, recorded in the command
    options = Options(out=Path(args.out), runs=args.runs, jobs=args.jobs, quick=args.quick, backend=args.backend,
                      scheduler=args.scheduler, progress=not args.no_progress, duration=args.duration,
                      landmarks=args.landmarks, sequences=list(args.sequences), command=command(args),
                      vision=args.vision, tracker=args.tracker)  # fmt: skip
    for path in reproduce(args.experiment, options):
        print(path)
    return 0
