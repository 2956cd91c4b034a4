"""fls, ri-fls and fej-fls against GTSAM's IncrementalFixedLagSmoother (``gtsam-inc-fls``, 1 s lag) on the same
streams: CPU ms per frame (median and mean over every frame of every stream) and ATE (posyaw, mean over the
streams), with ratios to GTSAM, in one run.

Both sides compute the newest state's 15x15 covariance at every frame: the engine always does (inside its step,
from the last LM factorization), GTSAM with ``covariance: true`` (a Bayes-tree marginal query). GTSAM's time is
shown without and with that query; the ratios are against the one with it (the same work). CPU time
(``time.process_time``) of each frame's call, which for slamlens includes its one Python -> C++ crossing and for
GTSAM the adapter that builds the frame's factors; single-threaded, never asserted anywhere.

``--repeat N`` runs every estimator N times on each stream, the N rounds interleaved (fls, ri-fls, fej-fls,
GTSAM, then again), and keeps each one's round of lowest median: on a shared machine whose load comes and goes
over minutes, a ratio of two runs minutes apart moves by tens of percent; the least loaded round of each is the
closer estimate of what the code costs. The estimates are deterministic, so the ATE is every round's.

Streams: ``--seeds`` P2 mono torus streams of ``--duration`` s (10 Hz camera), and with ``--replay`` the built-in
20 Hz stereo EuRoC-like replay with 150 landmarks per frame (``--replay-duration`` s). Streams are kept in
``--out``, so a second call only re-runs the estimators.

Run: .venv/bin/python benchmarks/fls_vs_gtsam.py --out /tmp/fls_gtsam [--seeds 0,1,2,3,4,5] [--duration 60]
[--replay] [--estimators fls,ri-fls,fej-fls,gtsam-inc-fls] [--set key=value ...] [--repeat N] [--results DIR]
"""

from pathlib import Path

from bench_common import script_parser, simulate_builtin, write_table  # first: pins numpy's BLAS to one thread

import numpy as np

from slamlens.experiments.metrics import run_ate
from slamlens.io.run_output import read_run_output

PEER = "gtsam-inc-fls"
ESTIMATORS = ("fls", "ri-fls", "fej-fls", PEER)


def run_estimator(name, stream_dir, out_dir, overrides):
    """Run ``name`` on one stream; returns (per-frame CPU seconds, the same with GTSAM's covariance query, ATE m)."""
    if name.startswith("gtsam"):
        from slamlens.peers import run_peer

        run_peer(name, stream_dir, out_dir, {"covariance": True})
    else:
        from slamlens.estimators.runner import run_stream

        run_stream(stream_dir, out_dir, name, list(overrides), progress=False)
    run = read_run_output(out_dir)
    if run.info["status"] != "ok":
        raise RuntimeError(f"{name} on {stream_dir}: {run.info.get('message', '')}")
    cpu = np.asarray(run.timing["per_frame_cpu_seconds"], dtype=float)
    covariance = np.asarray(run.timing.get("per_frame_covariance_cpu_seconds", np.zeros_like(cpu)), dtype=float)
    return cpu, cpu + covariance, run_ate(out_dir, "posyaw").translation_rmse_m


def least_loaded(rounds):
    """Of one estimator's rounds on a stream (each as run_estimator returns it), the one whose per-frame CPU with
    the covariance has the lowest median."""
    return min(rounds, key=lambda run: float(np.median(run[1])))


def streams_of(args):
    """{label: stream folder}, simulated into ``args.out`` where missing."""
    from slamlens.sim.torus import simulate_torus

    streams = {}
    for seed in (int(s) for s in args.seeds.split(",") if s.strip()):
        folder = args.out / f"torus_{args.duration:g}s_{seed}"
        if not (folder / "stream.yaml").is_file():
            simulate_torus(folder, seed=seed, duration=args.duration, progress=False)
        streams[f"torus seed {seed}"] = folder
    if args.replay:
        folder = args.out / f"replay_stereo20hz_{args.replay_duration:g}s"
        if not (folder / "stream.yaml").is_file():
            simulate_builtin(folder, args.replay_duration, 150, seed=0, frame_rate=20.0)
        streams["stereo replay"] = folder
    return streams


def summary_rows(results, names):
    """One row per (scene, estimator): CPU median / mean over all frames, mean ATE, ratios to the peer."""
    rows = []
    for scene in ("torus", "stereo replay"):
        chosen = {n: [r for r in results if r["scene"] == scene and r["estimator"] == n] for n in names}
        if not any(chosen.values()):
            continue
        stats = {}
        for name, runs in chosen.items():
            cpu = np.concatenate([r["cpu"] for r in runs])
            with_cov = np.concatenate([r["cpu_with_covariance"] for r in runs])
            stats[name] = dict(median=1e3 * np.median(with_cov), mean=1e3 * np.mean(with_cov),
                               median_plain=1e3 * np.median(cpu), mean_plain=1e3 * np.mean(cpu),
                               ate=float(np.mean([r["ate"] for r in runs])), streams=len(runs))  # fmt: skip
        peer = stats.get(PEER)
        for name, s in stats.items():
            ratio = (lambda key: s[key] / peer[key]) if peer else (lambda key: None)  # noqa: E731
            rows.append([scene, name, s["streams"], round(s["median_plain"], 2), round(s["mean_plain"], 2),
                         round(s["median"], 2), round(s["mean"], 2), round(s["ate"], 4),
                         *(None if ratio(k) is None else round(ratio(k), 3) for k in ("median", "mean", "ate"))])  # fmt: skip
    return rows


SUMMARY_HEADER = ["scene", "estimator", "streams", "CPU median [ms] (no cov.)", "CPU mean [ms] (no cov.)",
                  "CPU median [ms] (with cov.)", "CPU mean [ms] (with cov.)", "ATE [m]",
                  "median / GTSAM", "mean / GTSAM", "ATE / GTSAM"]  # fmt: skip
PER_STREAM_HEADER = ["stream", "estimator", "frames", "CPU median [ms]", "CPU mean [ms]", "ATE [m]"]


def main():
    parser = script_parser(__doc__, "folder for the streams and runs")
    parser.add_argument("--seeds", default="0,1,2,3,4,5", help="torus seeds (empty: none)")
    parser.add_argument("--duration", type=float, default=60.0, help="seconds per torus stream")
    parser.add_argument("--replay", action="store_true", help="also the 20 Hz stereo replay, 150 landmarks/frame")
    parser.add_argument("--replay-duration", type=float, default=15.0, help="seconds of the replay (300 frames)")
    parser.add_argument("--estimators", default=",".join(ESTIMATORS))
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override for the slamlens presets (repeatable)")
    parser.add_argument("--repeat", type=int, default=1,
                        help="rounds per stream, interleaved; each estimator's least loaded round is kept")
    parser.add_argument("--results", type=Path, help="also write fls_vs_gtsam.md / .csv and per_stream.* here")
    args = parser.parse_args()
    names = [n.strip() for n in args.estimators.split(",") if n.strip()]
    if args.repeat < 1:
        parser.error(f"--repeat {args.repeat}: expected at least 1 round")
    results = []
    for label, stream in streams_of(args).items():
        rounds = {name: [] for name in names}
        for _ in range(args.repeat):
            for name in names:
                run_name = name if name.startswith("gtsam") or not args.set else f"{name}_{'_'.join(args.set)}"
                rounds[name].append(run_estimator(name, stream, args.out / "runs" / stream.name / run_name, args.set))
        for name in names:
            cpu, with_cov, ate = least_loaded(rounds[name])
            scene = "torus" if label.startswith("torus") else label
            results.append(dict(scene=scene, stream=label, estimator=name, cpu=cpu, cpu_with_covariance=with_cov,
                                ate=ate))  # fmt: skip
            print(f"{label:>16} {name:>14}: {len(cpu)} frames, CPU median {1e3 * np.median(with_cov):.2f} ms, "
                  f"mean {1e3 * np.mean(with_cov):.2f} ms (with covariance), ATE {ate:.4f} m", flush=True)
    rows = summary_rows(results, names)
    per_stream = [[r["stream"], r["estimator"], len(r["cpu"]), round(1e3 * np.median(r["cpu_with_covariance"]), 2),
                   round(1e3 * np.mean(r["cpu_with_covariance"]), 2), round(r["ate"], 4)] for r in results]  # fmt: skip
    overrides = f"; slamlens overrides: {' '.join(args.set)}" if args.set else ""
    overrides += f"; least loaded of {args.repeat} interleaved rounds" if args.repeat > 1 else ""
    comments = [f"{args.seeds.count(',') + 1 if args.seeds.strip() else 0} torus streams of {args.duration:g} s"
                f"{', the 20 Hz stereo replay' if args.replay else ''}; CPU per frame; both sides compute the newest "
                f"state's covariance ('with cov.': GTSAM's marginal query added; slamlens always includes it); "
                f"ratios of the with-covariance times{overrides}"]  # fmt: skip
    if args.results:
        print(write_table(args.results, "fls_vs_gtsam", SUMMARY_HEADER, rows, comments))
        write_table(args.results, "per_stream", PER_STREAM_HEADER, per_stream, comments)
    else:
        from slamlens.io.tables import markdown_table

        print(comments[0] + "\n\n" + markdown_table(SUMMARY_HEADER, rows))


if __name__ == "__main__":
    main()
