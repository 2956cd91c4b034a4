"""``slamlens run``: one estimator on one input, written as a run folder (trajectory.txt, states.csv,
covariance.npz, timing.json, run.json).

INPUT is a measurement-stream folder, an ASL folder (EuRoC, TUM-VI) or a ROS bag (``FILE.bag``, a ROS 2 bag folder;
with ``--calibration``): the front end runs first, or its cache is reused.
Estimators are the presets (``slamlens presets``) or the GTSAM peers ``gtsam-isam2``, ``gtsam-inc-fls`` and
``gtsam-batch-fls``.
"""

import sys
from pathlib import Path

from slamlens.cli.input_options import add_input_arguments, sequence_input
from slamlens.cli.ranges import number_in
from slamlens.estimator_names import PEERS, is_peer
from slamlens.estimators.presets import PRESETS
from slamlens.io.trajectory_formats import FORMATS


def register(subparsers):
    p = subparsers.add_parser("run", help="run an estimator preset (or a GTSAM peer) on a stream or EuRoC folder")
    p.add_argument("input", help="measurement-stream folder, ASL folder (EuRoC, TUM-VI) or ROS bag")
    p.add_argument("--estimator", required=True, metavar="NAME",
                   help=f"one of {', '.join(PRESETS)}, {', '.join(PEERS)}")  # fmt: skip
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a preset setting (repeatable)")  # fmt: skip
    p.add_argument("--out", required=True, help="run folder to write")
    p.add_argument("--max-frames", type=number_in(1, kind=int), default=None, help="stop after this many frames")
    p.add_argument("--tracker", default="brisk", choices=("brisk", "klt"), help="front end for ASL folders and bags")
    p.add_argument("--cache", default=None, help="front-end cache folder (default: OUT/../.cache)")
    add_input_arguments(p)
    p.add_argument("--seed", type=int, default=None, help="recorded in run.json")
    p.add_argument("--record-landmarks", action="store_true",
                   help="also write landmarks.csv: each track triangulated at its first stereo frame and placed with "
                        "the estimated pose (for slamlens view)")  # fmt: skip
    p.add_argument("--view", action="store_true",
                   help="stream the run to the rerun viewer as it goes (spawned if there is a display, else a "
                        "recording OUT.rrd beside the run folder); GTSAM peers: the finished run")  # fmt: skip
    p.add_argument("--save", default=None, metavar="FILE.rrd",
                   help="write the live view (--view, implied) to FILE.rrd as the run goes, no viewer")  # fmt: skip
    p.add_argument("--format", choices=FORMATS, default="tum",
                   help="also write the trajectory as trajectory_euroc.csv or trajectory_kitti.txt (trajectory.txt, "
                        "TUM, is always written)")  # fmt: skip
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=run)


def _stream_folder(args):
    from slamlens.datasets.euroc import is_euroc_folder
    from slamlens.io.rosbag import is_rosbag

    path = Path(args.input)
    if (path / "stream.yaml").exists():
        return path
    if is_euroc_folder(path) or is_rosbag(path):
        from slamlens.frontend import ensure_frontend_stream

        cache = Path(args.cache) if args.cache else Path(args.out).resolve().parent / ".cache"
        return ensure_frontend_stream(sequence_input(args), cache, tracker=args.tracker,
                                      progress=not args.no_progress,
                                      log=lambda msg: print(msg, file=sys.stderr))  # fmt: skip
    raise ValueError(f"{path}: neither a measurement stream (no stream.yaml), an ASL folder (no mav0/) nor a ROS "
                     "bag (FILE.bag, or a folder with metadata.yaml)")


def _live_view(args):
    """The LiveView of ``--view`` / ``--save``, or None."""
    if not (args.view or args.save):
        return None
    from slamlens.eval.viewer import LiveView, has_display

    save = args.save
    if save is None and not has_display():
        save = Path(args.out).with_name(Path(args.out).name + ".rrd")
        print(f"slamlens run: no display: the view is recorded in {save} (open it with: rerun {save})",
              file=sys.stderr)  # fmt: skip
    return LiveView(Path(args.out).name, save=save)


def run(args):
    import time

    if args.save is not None and Path(args.save).suffix != ".rrd":
        raise ValueError(f"--save {args.save}: expected a rerun recording file name ending in .rrd")
    # The estimator and its --set items are checked before any work (a EuRoC folder's front end can take minutes).
    if is_peer(args.estimator):
        from slamlens.peers import PeerSettings, run_peer
        from slamlens.settings_overrides import parse_overrides

        peer_settings = parse_overrides(PeerSettings, args.overrides)
        PeerSettings.from_dict(peer_settings)
    else:
        from slamlens.estimators.presets import caveats, resolve
        from slamlens.estimators.runner import run_stream

        notes = caveats(resolve(args.estimator, args.overrides))
    cpu_start = time.process_time()
    stream = _stream_folder(args)
    cpu_frontend = time.process_time() - cpu_start
    view = _live_view(args)
    if is_peer(args.estimator):
        result = run_peer(args.estimator, stream, args.out, peer_settings)
        failure = "" if result.ok else result.message
    else:
        for note in notes:
            print(f"slamlens run: note: {note}", file=sys.stderr)
        result = run_stream(stream, args.out, args.estimator, args.overrides, progress=not args.no_progress,
                            max_frames=args.max_frames, seed=args.seed, on_frame=view)  # fmt: skip
        failure = result.failure
        if result.status == "degraded":
            print(f"slamlens run: warning: {result.message} (health.csv in {args.out} has every frame)",
                  file=sys.stderr)  # fmt: skip
    if failure:
        print(f"slamlens run: estimator failed: {failure} (partial run written to {args.out})", file=sys.stderr)
        if view is not None:
            view.finish()
        return 3
    if args.record_landmarks:
        from slamlens.eval.run_landmarks import record_landmarks

        print(f"recorded {record_landmarks(stream, args.out)} landmarks in {Path(args.out) / 'landmarks.csv'}")
    if args.format != "tum":
        from slamlens.eval.inputs import load_trajectory
        from slamlens.io.trajectory_formats import write_trajectory

        name = "trajectory_euroc.csv" if args.format == "euroc" else "trajectory_kitti.txt"
        write_trajectory(Path(args.out) / name, load_trajectory(args.out), args.format)
    print(f"wrote {args.out}")
    if not (Path(args.input) / "stream.yaml").exists():
        _print_real_time_factor(stream, cpu_frontend, time.process_time() - cpu_start - cpu_frontend)
    if view is not None:
        view.finish(args.out)
    return 0


def _print_real_time_factor(stream_dir, cpu_frontend, cpu_backend):
    """For image input: seconds of recording per CPU second of this command (front end, from its cache when
    it was already run, plus back end)."""
    from slamlens.io.stream import Stream

    times = Stream.open(stream_dir).frame_times_ns
    duration = (int(times[-1]) - int(times[0])) * 1e-9 if len(times) > 1 else 0.0
    total = cpu_frontend + cpu_backend
    print(f"{duration:.1f} s of images in {total:.1f} CPU s (front end {cpu_frontend:.1f}, back end "
          f"{cpu_backend:.1f}): real-time factor {duration / max(total, 1e-9):.2f}")
