"""``slamlens frontend INPUT --out DIR [--tracker brisk|klt] [--stats]``: images to a measurement stream.

INPUT is an ASL folder (EuRoC, TUM-VI) or a ROS bag (with ``--calibration``)."""

from slamlens.cli.input_options import add_input_arguments, sequence_input


def register(subparsers):
    p = subparsers.add_parser("frontend", help="run the stereo front end on an ASL folder or a ROS bag, write a stream")
    p.add_argument("input", help="ASL sequence folder (or its mav0 folder), ROS 1 bag or ROS 2 bag folder")
    p.add_argument("--out", required=True, help="stream directory to write")
    p.add_argument("--tracker", choices=["brisk", "klt"], default="brisk",
                   help="brisk: P1's descriptor matching (default); klt: pyramidal Lucas-Kanade tracking")
    p.add_argument("--stats", action="store_true", help="print per-frame statistics and a summary")
    p.add_argument("--max-frames", type=int, default=None, help="use only the first N stereo pairs")
    add_input_arguments(p)
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a front-end setting (slamlens.frontend.FrontendSettings), e.g. max_epipolar_px=1.5")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args):
    import sys

    from slamlens.frontend.frame_stats import format_summary, format_table
    from slamlens.frontend.run import run_frontend
    from slamlens.frontend.settings import FrontendSettings

    settings = FrontendSettings().with_overrides(args.overrides)
    result = run_frontend(sequence_input(args), args.out, tracker=args.tracker, settings=settings,
                          max_frames=args.max_frames, groundtruth=args.groundtruth, progress=not args.no_progress,
                          log=lambda message: print(message, file=sys.stderr))  # fmt: skip
    if args.stats:
        print(format_table(result.stats))
        print()
        print(format_summary(result.summary))
    print(f"wrote {result.stream_path} ({len(result.stats)} frames, {len(result.skipped)} skipped, "
          f"{result.track_lengths.size} landmarks, tracker {result.tracker})")
    return 0
