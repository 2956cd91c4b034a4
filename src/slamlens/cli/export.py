"""``slamlens export TRAJECTORY --format tum|euroc|kitti --out FILE``: a run's trajectory (or a ground truth) in
the format another tool reads (:mod:`slamlens.io.trajectory_formats`)."""


def register(subparsers):
    from slamlens.io.trajectory_formats import FORMATS

    p = subparsers.add_parser("export", help="write a run's trajectory (or a ground truth) as TUM, EuRoC or KITTI")
    p.add_argument("trajectory", help="run folder, TUM file, or ASL states / pose CSV")
    p.add_argument("--format", choices=FORMATS, default="tum", help="output format (default: tum)")
    p.add_argument("--out", required=True, help="file to write (kitti: also <stem>_times.txt beside it)")
    p.set_defaults(func=run)


def run(args):
    from slamlens.eval.inputs import load_trajectory
    from slamlens.io.trajectory_formats import write_trajectory

    written = write_trajectory(args.out, load_trajectory(args.trajectory), args.format)
    print(f"wrote {', '.join(map(str, written))} ({args.format})")
    return 0
