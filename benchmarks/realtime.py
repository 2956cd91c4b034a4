"""Real-time check (issue 19): CPU ms per frame of the presets on 20 Hz stereo replays of real EuRoC flights, against
the 25 ms budget and against GTSAM's IncrementalFixedLagSmoother (``gtsam-inc-fls``, 1 s lag) in the same run.

Each replay is ``slamlens simulate euroc-replay`` of a ground truth window (``--replays NAME:START:SECONDS``; the
defaults are 40 s windows of V1_01, of MH_04 at its fastest (1.3 m/s) and of V1_03 at its fastest turning (0.8
rad/s mean)), stereo at 20 Hz with 150 landmarks per frame and long tracks (``--track-loss``, 0.01 per frame
instead of the simulator's 0.05: median track 40 frames, up to 300). Streams are kept in ``--out``, so a second
call only re-runs the estimators on the same measurements.

Per estimator and replay: CPU per frame (``time.process_time`` around each frame's call, as the run records it:
slamlens' one Python -> C++ crossing, GTSAM's adapter + ``update()`` + estimate + the newest state's marginal, the
same work as the engine's per-frame covariance) as median, 90th percentile, max and mean, the number of frames
over the budget, the median's ratio to GTSAM's, and the ATE (position + yaw alignment). "<= budget" judges the 90th
percentile. A run that fails is a row with the frames it ran and its failure. Single-threaded; times are of this
machine and run, never asserted anywhere.

Run: .venv/bin/python benchmarks/realtime.py --out /tmp/realtime [--results results/benchmarks/realtime]
[--estimators msckf,okvis-3-5,...] [--with-tradeoffs] [--set key=value ...] [--replays V1_01_easy:20:40,...]
[--budget-ms 25]
"""

from pathlib import Path

from bench_common import cell, replay_config, script_parser, write_table  # first: pins numpy's BLAS to one thread

import numpy as np

from slamlens.experiments.metrics import run_ate
from slamlens.io.run_output import COMPLETED, read_run_output

PEER = "gtsam-inc-fls"
# label -> (preset, its own overrides): the presets of issue 19 item 4, OKVIS at P1's two sizes (window-keyframes).
ESTIMATORS = {
    "msckf": ("msckf", ()),
    "fej-msckf": ("fej-msckf", ()),
    "okvis-3-5": ("okvis", ()),
    "okvis-10-5": ("okvis", ("window=10",)),
    "fls": ("fls", ()),
    "ri-fls": ("ri-fls", ()),
    "fej-fls": ("fej-fls", ()),
    "swf": ("swf", ()),
    PEER: (PEER, ()),
}
# What trades accuracy for time, measured beside the presets (``--with-tradeoffs``): the fixed-lag smoothers with a
# budget on the landmarks re-anchored at once (the first marginalization otherwise re-anchors every landmark of
# the first frame), and swf without its landmark-dense prior (not P1's exact SWF). Beside them, for the A/B in one
# run, the fixed-lag smoothers marginalizing every leaving state at once (the same estimate, but the re-anchored
# landmarks then sit in a dense prior for a frame: `delayed_marginalization`, docs/speed-and-scaling.md).
TRADEOFFS = {
    "fls-at-once": ("fls", ("delayed_marginalization=false",)),
    "ri-fls-at-once": ("ri-fls", ("delayed_marginalization=false",)),
    "fej-fls-at-once": ("fej-fls", ("delayed_marginalization=false",)),
    "fls-budget20": ("fls", ("max_reanchored=20",)),
    "ri-fls-budget20": ("ri-fls", ("max_reanchored=20",)),
    "fej-fls-budget20": ("fej-fls", ("max_reanchored=20",)),
    "swf-drop-shared": ("swf", ("drop_shared_observations=true",)),
}
ESTIMATORS.update(TRADEOFFS)
PRESET_LABELS = [label for label in ESTIMATORS if label not in TRADEOFFS]
REPLAYS = "V1_01_easy:20:40,MH_04_difficult:35:40,V1_03_difficult:40:40"


def parse_replays(text):
    """``NAME:START:SECONDS,...`` -> [(name, start s, seconds)]."""
    replays = []
    for item in (s.strip() for s in text.split(",") if s.strip()):
        parts = item.split(":")
        if len(parts) != 3:
            raise ValueError(f"replay {item!r}: expected NAME:START:SECONDS, e.g. MH_04_difficult:35:40")
        replays.append((parts[0], float(parts[1]), float(parts[2])))
    return replays


def simulated_replay(out, groundtruth_dir, name, start, seconds, track_loss, landmarks):
    """The stream folder of one replay window, simulated into ``out`` if missing."""
    from slamlens.sim.euroc_replay import simulate_euroc_replay

    folder = out / f"{name}_{start:g}s+{seconds:g}s_loss{track_loss:g}"
    if not (folder / "stream.yaml").is_file():
        groundtruth = Path(groundtruth_dir) / f"{name}.txt"
        if not groundtruth.is_file():
            raise FileNotFoundError(f"no ground truth {groundtruth} (set --groundtruth to EuRoC's TUM files)")
        config = replay_config(seconds, landmarks, 20.0, start=start, p_loss=track_loss)
        simulate_euroc_replay(folder, groundtruth, seed=0, config=config, progress=False)
    return folder


def run_estimator(label, stream_dir, out_dir, overrides, reuse=False):
    """Per-frame CPU seconds, the posyaw ATE (NaN if the run failed) and the failure ("" if none) of one estimator
    on one stream; with ``reuse`` a finished run folder of an earlier call is read instead of run again."""
    preset, own = ESTIMATORS[label]
    if not (reuse and (Path(out_dir) / "run.json").is_file()):
        if preset.startswith("gtsam"):
            from slamlens.peers import run_peer

            run_peer(preset, stream_dir, out_dir, {"covariance": True})
        else:
            from slamlens.estimators.runner import run_stream

            run_stream(stream_dir, out_dir, preset, [*own, *overrides], progress=False)
    run = read_run_output(out_dir)
    cpu = np.asarray(run.timing["per_frame_cpu_seconds"], dtype=float)
    cpu = cpu + np.asarray(run.timing.get("per_frame_covariance_cpu_seconds", np.zeros_like(cpu)), dtype=float)
    if run.info["status"] not in COMPLETED:
        return cpu, float("nan"), f"{run.info['status']}: {run.info.get('message', '')}"
    return cpu, run_ate(out_dir, "posyaw").translation_rmse_m, ""


HEADER = ["replay", "estimator", "frames", "CPU median [ms]", "p90 [ms]", "max [ms]", "mean [ms]",
          "frames > budget", "p90 <= budget", "median / GTSAM", "ATE [m]", "note"]  # fmt: skip


def table_rows(results, budget_ms):
    rows = []
    for replay in dict.fromkeys(r["replay"] for r in results):
        mine = [r for r in results if r["replay"] == replay]
        peer = next((r for r in mine if r["estimator"] == PEER), None)
        peer_median = np.median(peer["cpu_ms"]) if peer else None
        for r in mine:
            ms = r["cpu_ms"]
            if len(ms) == 0:
                rows.append([replay, r["estimator"], 0, *[None] * 8, r["failure"][:160]])
                continue
            p90 = np.percentile(ms, 90)
            ratio = np.median(ms) / peer_median if peer_median else None
            rows.append([replay, r["estimator"], len(ms), cell(np.median(ms), 2), cell(p90, 2), cell(ms.max(), 1),
                         cell(ms.mean(), 2), int((ms > budget_ms).sum()), "yes" if p90 <= budget_ms else "no",
                         cell(ratio, 3), cell(r["ate"], 4), r["failure"][:160]])  # fmt: skip
    return rows


def main():
    parser = script_parser(__doc__, "folder for the streams and runs")
    parser.add_argument("--replays", default=REPLAYS, help=f"NAME:START:SECONDS windows (default {REPLAYS})")
    parser.add_argument("--groundtruth", type=Path, default=Path("../shared/data/euroc/groundtruth"),
                        help="folder of EuRoC's TUM ground truths (default ../shared/data/euroc/groundtruth)")
    parser.add_argument("--track-loss", type=float, default=0.01, help="per-frame track loss (default 0.01)")
    parser.add_argument("--landmarks", type=int, default=150, help="tracked landmarks per frame (default 150)")
    parser.add_argument("--estimators", default=",".join(PRESET_LABELS),
                        help=f"comma-separated labels (default: the presets and the peer; also {', '.join(TRADEOFFS)})")
    parser.add_argument("--with-tradeoffs", action="store_true", help=f"also {', '.join(TRADEOFFS)}")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override for every slamlens preset (repeatable)")
    parser.add_argument("--budget-ms", type=float, default=25.0, help="CPU budget per frame (default 25 ms)")
    parser.add_argument("--results", type=Path, help="also write realtime.md / .csv here")
    parser.add_argument("--reuse", action="store_true",
                        help="read the run folders an earlier call left in --out instead of running them again")
    args = parser.parse_args()
    labels = [n.strip() for n in args.estimators.split(",") if n.strip()]
    labels += [n for n in TRADEOFFS if args.with_tradeoffs and n not in labels]
    unknown = [n for n in labels if n not in ESTIMATORS]
    if unknown:
        parser.error(f"unknown estimator(s) {', '.join(unknown)}: expected some of {', '.join(ESTIMATORS)}")
    try:
        replays = parse_replays(args.replays)
    except ValueError as exc:
        parser.error(str(exc))
    results = []
    for name, start, seconds in replays:
        stream = simulated_replay(args.out, args.groundtruth, name, start, seconds, args.track_loss, args.landmarks)
        replay = f"{name} {start:g}-{start + seconds:g} s"
        for label in labels:
            own_overrides = [] if label == PEER else args.set
            run_name = "_".join([label.replace(" ", ""), *own_overrides])
            cpu, ate, failure = run_estimator(label, stream, args.out / "runs" / stream.name / run_name, own_overrides,
                                              args.reuse)  # fmt: skip
            results.append(dict(replay=replay, estimator=label, cpu_ms=1e3 * cpu, ate=ate, failure=failure))
            print(f"{replay:>28} {label:>14}: {len(cpu)} frames, CPU median {1e3 * np.median(cpu):.2f} ms, "
                  f"p90 {1e3 * np.percentile(cpu, 90):.2f}, max {1e3 * cpu.max():.1f}, ATE {ate:.4f} m {failure}",
                  flush=True)  # fmt: skip
    overrides = f"; slamlens overrides: {' '.join(args.set)}" if args.set else ""
    comments = [f"20 Hz stereo euroc-replays, {args.landmarks} landmarks per frame, track loss {args.track_loss:g} "
                f"per frame; CPU per frame (process time of each frame's call; GTSAM with its newest-state marginal); "
                f"budget {args.budget_ms:g} ms judged on the 90th percentile; ATE after position + yaw alignment"
                f"{overrides}"]  # fmt: skip
    rows = table_rows(results, args.budget_ms)
    if args.results:
        print(write_table(args.results, "realtime", HEADER, rows, comments))
    else:
        from slamlens.io.tables import markdown_table

        print(comments[0] + "\n\n" + markdown_table(HEADER, rows))


if __name__ == "__main__":
    main()
