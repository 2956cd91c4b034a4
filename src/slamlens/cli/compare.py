"""``slamlens compare --scenes torus,replay:V1_01 --runs N --presets all --charts traditional,right_invariant
--fej off,on [--peers gtsam-inc-fls,gtsam-isam2] --out DIR``: every preset x chart x FEJ (and the GTSAM peers)
on the same N streams per scene, in one table of accuracy (ATE), consistency (NEES against its 95 % band) and
cost (CPU ms per frame), with a Pareto plot and NEES histories per scene.

Streams and runs are cached under DIR like ``slamlens reproduce``'s (an interrupted comparison resumes), on local
processes or a Dask cluster. ``--quick`` is a smoke test of a few seconds of CPU per combination.
"""

import shlex
from pathlib import Path

from slamlens.experiments.compare import BATCH_RUNS, DEFAULT_STEREO_BASELINE_M, SCENE_KINDS
from slamlens.cli.reproduce import check_run_counts
from slamlens.experiments.runner import BACKENDS


def register(subparsers):
    p = subparsers.add_parser("compare", help="presets x charts x FEJ (and GTSAM peers) on the same streams: "
                                              "ATE, NEES and CPU per frame in one table",
                              description=__doc__.split("\n\n")[0])  # fmt: skip
    p.add_argument("--scenes", default="torus", help=f"comma-separated: {', '.join(SCENE_KINDS)} (default torus)")
    p.add_argument("--runs", type=int, default=None, help="streams per simulated scene (default 25, quick 2)")
    p.add_argument("--presets", default="all", help="comma-separated presets, or all")
    p.add_argument("--batch-runs", type=int, default=None,
                   help=f"batch runs on the first N streams of a scene (default {BATCH_RUNS}: its cost grows with "
                        "the square of a run's length)")
    p.add_argument("--charts", default="traditional,right_invariant", help="traditional, right_invariant")
    p.add_argument("--fej", default="off,on", help="off, on (on: first-estimate Jacobians + body-frame IMU error)")
    p.add_argument("--peers", default="none",
                   help="comma-separated GTSAM peers (gtsam-inc-fls, gtsam-batch-fls, gtsam-isam2) or none")
    p.add_argument("--duration", type=float, default=None, help="seconds of each simulated stream (default 60)")
    p.add_argument("--landmarks", type=int, default=None, help="target landmarks per frame (default 40)")
    p.add_argument("--stereo-baseline", type=float, default=DEFAULT_STEREO_BASELINE_M,
                   help="baseline of the torus-stereo scene [m]")  # fmt: skip
    p.add_argument("--out", required=True, help="output folder (table, figures, cached streams and runs)")
    p.add_argument("--jobs", type=int, default=None, help="parallel runs (default: all cores)")
    p.add_argument("--backend", default="processes", choices=BACKENDS)
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="Dask scheduler address")
    p.add_argument("--quick", action="store_true", help="2 runs of 5 s streams: a smoke test")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=run)


def command(args):
    """The command line that makes this table again (the parsed options spelled out; not --no-progress)."""
    words = ["slamlens", "compare", "--scenes", args.scenes, "--presets", args.presets, "--charts", args.charts,
             "--fej", args.fej, "--peers", args.peers, "--out", str(args.out)]  # fmt: skip
    for name in ("runs", "batch_runs", "duration", "landmarks", "jobs", "scheduler"):
        if getattr(args, name) is not None:
            words += [f"--{name.replace('_', '-')}", str(getattr(args, name))]
    if args.stereo_baseline != DEFAULT_STEREO_BASELINE_M:
        words += ["--stereo-baseline", str(args.stereo_baseline)]
    if args.backend != "processes":
        words += ["--backend", args.backend]
    if args.quick:
        words.append("--quick")
    return shlex.join(words)


def run(args):
    from slamlens.experiments import compare as cmp
    from slamlens.experiments.options import Options

    check_run_counts(args)
    if not args.stereo_baseline > 0:
        raise ValueError(f"--stereo-baseline must be positive, got {args.stereo_baseline}")
    options = Options(out=Path(args.out), runs=args.runs, jobs=args.jobs, quick=args.quick, backend=args.backend,
                      scheduler=args.scheduler, progress=not args.no_progress, duration=args.duration,
                      landmarks=args.landmarks, command=command(args))  # fmt: skip
    charts, fejs = cmp.parse_axes(args.charts, args.fej)
    batch_runs = cmp.BATCH_RUNS if args.batch_runs is None else args.batch_runs
    combos = cmp.combinations(cmp.parse_presets(args.presets), charts, fejs, cmp.parse_peers(args.peers), batch_runs)
    scenes = cmp.parse_scenes(args.scenes, options.sizes(cmp.FULL, cmp.QUICK), args.stereo_baseline)
    for path in cmp.compare(options, scenes, combos):
        print(path)
    return 0
