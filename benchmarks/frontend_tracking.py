"""The front end over rendered flights beside the real frames: stereo matches, track lengths, pixel errors.

For each ``--sequences`` ground truth: render ``--duration`` s from ``--start`` s into ``WORK/rendered/<seq>`` (kept, reused when this renderer version wrote it), run the BRISK and KLT front ends,
and compute ``slamlens.eval.track_accuracy.tracking_statistics`` (errors against the true projections); then the
same front ends and statistics (no truth) on the 95 real V1_01_easy_head frames. Writes
``OUT/frontend_tracking.md`` / ``.csv`` with the CPU seconds of each step (``time.process_time``).
With ``--flight`` each sequence is rendered over its whole flight (take-off to landing,
``slamlens.experiments.sequences.flight_window``) instead of ``--start``/``--duration``. With ``--drop-images``
each rendered flight's PNGs are deleted once its statistics are written (disk). A rerun with the same ``--work``
resumes: a sequence whose front-end streams are complete and were written by this front end's version and settings
is not rendered or tracked again (its CPU times are the ones recorded then), one whose images were dropped before
its streams were written is rendered again.
``--set key=value`` changes a front-end setting (e.g. ``brisk_octaves=0``); its streams are kept apart from the
defaults'.

Run: ``.venv/bin/python benchmarks/frontend_tracking.py --out results/frontend_tracking --work /tmp/fe_work
--sequences V1_01_easy V1_02_medium --start 15 --duration 10`` (or ``--flight --drop-images`` for whole flights)
"""

import bench_common  # noqa: F401  (pins BLAS to one thread first)

import json  # noqa: E402
import shutil  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

from bench_common import cell, script_parser, write_table  # noqa: E402

from slamlens.datasets.paths import shared_data_dir  # noqa: E402
from slamlens.eval.track_accuracy import tracking_statistics  # noqa: E402
from slamlens.experiments.sequences import flight_window  # noqa: E402
from slamlens.frontend import FrontendSettings, run_frontend  # noqa: E402
from slamlens.frontend.cache import frontend_identity  # noqa: E402
from slamlens.sim.euroc_replay import ReplayConfig  # noqa: E402
from slamlens.sim.image_replay import RenderConfig, render_euroc_replay_file, rendered_by_this_version  # noqa: E402

COLUMNS = [("stereo_matches_mean", "stereo/frame", 0), ("stereo_matches_min", "min", 0),
           ("track_length_median", "track len median", 1), ("track_length_p90", "p90", 1),
           ("tracks_ge_10", "tracks >= 10", 0), ("epipolar_px_median", "epipolar px median", 3),
           ("left_error_px_median", "left err px median", 3), ("left_outlier_rate", "outliers (> 3 px)", 4),
           ("left_sigma_px", "sigma px (inliers)", 3), ("right_error_px_median", "right err px median", 3),
           ("right_outlier_rate", "right outliers", 4)]  # fmt: skip


def groundtruth_file(data, name):
    folder = data / "euroc" / "groundtruth"
    states = folder / f"{name}_states.csv"
    return states if states.is_file() else folder / f"{name}.txt"


def main():
    parser = script_parser(__doc__, "result folder (table, rendered flights, front-end streams)")
    parser.add_argument("--sequences", nargs="+", default=["V1_01_easy", "V1_02_medium"])
    parser.add_argument("--start", type=float, default=15.0)
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--trackers", nargs="+", default=["klt", "brisk"])
    parser.add_argument("--flight", action="store_true", help="each sequence's whole flight (take-off to landing)")
    parser.add_argument("--drop-images", action="store_true")
    parser.add_argument("--work", type=Path, required=True, help="folder for the rendered flights and streams")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="front-end setting override")
    args = parser.parse_args()
    try:
        settings = FrontendSettings().with_overrides(args.set)
    except ValueError as exc:
        parser.error(str(exc))
    tag = "".join(f"_{item}" for item in args.set)  # streams of other settings do not overwrite these
    data = shared_data_dir()
    rows = []
    real = data / "euroc" / "V1_01_easy_head"
    for tracker in args.trackers:
        t0 = time.process_time()
        fe = run_frontend(real, args.work / "streams" / f"V1_01_real-{tracker}{tag}", tracker=tracker,
                          settings=settings, progress=True)  # fmt: skip
        fe_cpu = time.process_time() - t0
        stats = tracking_statistics(fe.stream_path)
        rows.append(["V1_01_easy_head real (static, rotors on)", tracker, stats["frames"],
                     *(cell(stats.get(k), d) for k, _, d in COLUMNS), cell(fe_cpu / stats["frames"] * 1e3, 1),
                     None])  # fmt: skip
    identity = {tracker: frontend_identity(tracker, settings) for tracker in args.trackers}
    for name in args.sequences:
        groundtruth = groundtruth_file(data, name)
        start, duration = flight_window(groundtruth) if args.flight else (args.start, args.duration)
        start, duration = round(start, 2), round(duration, 2)
        folder = args.work / "rendered" / f"{name}_{start:g}_{duration:g}"
        streams = {tracker: args.work / "streams" / f"{name}-{tracker}{tag}" for tracker in args.trackers}
        front_end_cpu = {tracker: _recorded_cpu(path, identity[tracker]) for tracker, path in streams.items()}
        missing = [tracker for tracker, cpu in front_end_cpu.items() if cpu is None]
        render_cpu = None  # the rendered folder of an earlier run is reused if this renderer version wrote it
        if missing and not (rendered_by_this_version(folder) and (folder / "mav0" / "cam0" / "data").is_dir()):
            shutil.rmtree(folder, ignore_errors=True)
            t0 = time.process_time()
            config = RenderConfig(replay=ReplayConfig(start=start, duration=duration))
            render_euroc_replay_file(folder, groundtruth, seed=0, config=config)
            render_cpu = time.process_time() - t0
        for tracker in args.trackers:
            if tracker in missing:
                t0 = time.process_time()
                run_frontend(folder, streams[tracker], tracker=tracker, settings=settings, progress=True)
                front_end_cpu[tracker] = time.process_time() - t0
                _record_cpu(streams[tracker], front_end_cpu[tracker], identity[tracker])
            stats = tracking_statistics(streams[tracker], folder)
            rows.append([f"{name} rendered {start:g}-{start + duration:g} s", tracker,
                         stats["frames"], *(cell(stats.get(k), d) for k, _, d in COLUMNS),
                         cell(front_end_cpu[tracker] / stats["frames"] * 1e3, 1), cell(render_cpu, 1)])  # fmt: skip
            render_cpu = None
        if args.drop_images:
            for cam in ("cam0", "cam1"):
                shutil.rmtree(folder / "mav0" / cam / "data", ignore_errors=True)
        _write(args, rows)
    print(_write(args, rows))


CPU_RECORD = "frontend_cpu.json"  # the benchmark's CPU seconds of the front end that wrote the stream beside it


def _record_cpu(stream_dir, seconds, identity):
    (stream_dir / CPU_RECORD).write_text(json.dumps({"cpu_s": seconds, "frontend": identity}))


def _recorded_cpu(stream_dir, identity):
    """CPU seconds of the complete front-end stream in ``stream_dir`` (recorded after it was written) if the front
    end ``identity`` (:func:`frontend_identity`) wrote it, else None."""
    path = stream_dir / CPU_RECORD
    if not (path.is_file() and (stream_dir / "stream.yaml").is_file()):
        return None
    record = json.loads(path.read_text())
    return record["cpu_s"] if record.get("frontend") == identity else None


def _write(args, rows):
    header = ["input", "tracker", "frames", *(h for _, h, _ in COLUMNS), "front end CPU ms/frame", "render CPU s"]
    comments = ["Front end on rendered flights (slamlens simulate euroc-replay --render, seed 0) and on the real "
                "frames. Errors are against the true projection of the scene point each track's first left pixel "
                "sees (drift and mismatches relative to the first detection); real frames have no scene truth.",
                f"Command: python benchmarks/frontend_tracking.py --out {args.out} --work WORK --sequences "
                f"{' '.join(args.sequences)} "
                + ("--flight" if args.flight else f"--start {args.start:g} --duration {args.duration:g}")
                + (" --drop-images" if args.drop_images else "")
                + "".join(f" --set {item}" for item in args.set)]  # fmt: skip
    return write_table(args.out, "frontend_tracking", header, rows, comments)


if __name__ == "__main__":
    main()
