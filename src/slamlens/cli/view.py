"""``slamlens view RUN [RUN ...] [--save FILE.rrd]``: the runs in the rerun 3-D viewer (:mod:`slamlens.eval.viewer`),
or, with ``--save``, the recording written to a file without a display (open it later with ``rerun FILE.rrd``)."""


def register(subparsers):
    p = subparsers.add_parser("view", help="show run folders in the rerun 3-D viewer (or --save a .rrd recording)")
    p.add_argument("runs", nargs="+", help="run folders (slamlens run --out; --record-landmarks adds landmarks)")
    p.add_argument("--save", default=None, metavar="FILE.rrd", help="write the recording here instead of showing it")
    p.set_defaults(func=run)


def run(args):
    from slamlens.eval.viewer import view_runs

    runs = view_runs(args.runs, save=args.save)
    where = args.save if args.save else "the rerun viewer"
    print(f"{len(runs)} run(s) to {where}: {', '.join(r.label for r in runs)}")
    return 0
