"""The OpenVINS-class MSCKF target: ``msckf`` with 11 clones on a stereo 10 Hz replay of the udel_gore
hand-held trajectory with 1 px noise and 100-150 tracked landmarks per frame, against 2 ms per frame (median),
and ``msckf`` with its default 5 clones against 1 ms; ATE beside them, and the ratio of each run's time to a
peer run in the same process and to msckf n = 5. The default peer is GTSAM's IncrementalFixedLagSmoother (1 s lag)
with smart stereo factors (``gtsam-inc-fls-smart``): with projection factors (``gtsam-inc-fls``) it stops on
this stream with GTSAM's IndeterminantLinearSystemException (frame 419 of seed 0).

The trajectory is ``trajectories/udel_gore.txt`` of the shared data (OpenVINS' simulation trajectory, TUM
columns plus six unused ones, 20 Hz, 172 s), replayed by ``slamlens.sim.euroc_replay`` with EuRoC's stereo
calibration and ADIS16448 IMU at 200 Hz. Times: "engine" is the C++ engine's own per-frame time
(timing.json ``backend_seconds``; what the targets are read against), "per frame" is the whole per-frame call
from Python (``per_frame_seconds``; for the GTSAM peer: adapter + update() + reading the estimate and its
covariance), the column the ratios use (the peer has no engine-only time). ATE after ``--align`` (default
posyaw, as in benchmarks/backends.py). Outputs in ``--out``: msckf_udel_gore.md, .csv, .png. Single-threaded;
times are of this machine and run, never asserted.

Run: .venv/bin/python benchmarks/msckf_udel_gore.py --out results/msckf_udel_gore [--duration 60]
     [--landmarks 125] [--peer gtsam-inc-fls-smart|gtsam-inc-fls|none]
"""

import sys
import tempfile
from pathlib import Path

from bench_common import cell, replay_config, save_figure, script_parser, time_stats, write_table  # first: BLAS

import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from tqdm import tqdm  # noqa: E402

from slamlens.datasets.paths import shared_data_dir  # noqa: E402
from slamlens.io.run_output import read_run_output  # noqa: E402

# (label, back end of benchmarks/backends.py, settings, target median ms or None)
RUNS = (("msckf n=11", "msckf", {"window": 11}, 2.0),
        ("msckf n=5", "msckf", {}, 1.0))  # fmt: skip
BASELINE = "msckf n=5"
HEADER = ["run", "frames", "engine median [ms]", "engine p90 [ms]", "engine mean [ms]", "target median [ms]",
          "meets target", "per frame median [ms]", "per frame p90 [ms]", "ATE [m]", "ATE [deg]", "per frame / peer",
          f"per frame / {BASELINE}", "status"]  # fmt: skip


def default_trajectory():
    return shared_data_dir() / "trajectories" / "udel_gore.txt"


def simulate(out_dir, trajectory, duration, landmarks, rate, seed, progress):
    """The stereo replay of ``trajectory`` into ``out_dir``; returns the simulator's counts."""
    from slamlens.sim.euroc_replay import simulate_euroc_replay

    config = replay_config(duration, landmarks, rate, pixel_sigma=1.0)
    return simulate_euroc_replay(out_dir, trajectory, seed=seed, config=config, progress=progress)


def measure_run(backends, label, name, settings, stream, out_dir, align):
    """benchmarks/backends.py's row for one back end plus the engine's own per-frame statistics and the raw
    per-frame seconds (for ratios over the frames two runs share)."""
    row = backends.measure(name, stream, out_dir, settings, align)
    timing = read_run_output(out_dir).timing
    row["label"] = label
    row["engine"] = time_stats(timing.get("backend_seconds"))
    row["seconds"] = np.asarray(timing.get("per_frame_seconds", []), dtype=float)
    return row


def ratio(row, ref):
    """Median per-frame time of ``row`` over that of ``ref``, both over the frames both ran (a failed run stops
    early)."""
    n = 0 if ref is None else min(row["seconds"].size, ref["seconds"].size)
    if n == 0:
        return None
    return float(np.median(row["seconds"][:n]) / np.median(ref["seconds"][:n]))


def table_rows(rows, targets, peer):
    base = next((r for r in rows if r["label"] == BASELINE), None)
    ref = next((r for r in rows if r["label"] == peer), None)
    out = []
    for r in rows:
        e, w, target = r["engine"] or {}, r["per_frame"] or {}, targets.get(r["label"])
        meets = None if target is None or not e else ("yes" if e["median_ms"] <= target else "no")
        mean = 1e3 * e["total_s"] / r["frames"] if e and r["frames"] else None
        out.append([r["label"], r["frames"], cell(e.get("median_ms")), cell(e.get("p90_ms")), cell(mean), target,
                    meets, cell(w.get("median_ms")), cell(w.get("p90_ms")), cell(r["ate_m"], 4),
                    cell(r["ate_deg"], 3), cell(ratio(r, ref)), cell(ratio(r, base)), r["status"]])  # fmt: skip
    return out


def plot(rows, targets, path):
    fig = Figure(figsize=(7, 4), layout="constrained")
    ax = fig.subplots()
    labels = [r["label"] for r in rows]
    x = np.arange(len(rows))
    for offset, part, name in ((-0.2, "engine", "engine"), (0.2, "per_frame", "per frame (Python call)")):
        med = [r[part]["median_ms"] if r.get(part) else np.nan for r in rows]
        p90 = [r[part]["p90_ms"] if r.get(part) else np.nan for r in rows]
        bars = ax.bar(x + offset, med, 0.4, label=f"{name} median")
        ax.scatter(x + offset, p90, marker="^", color=bars.patches[0].get_facecolor(), zorder=3, label=f"{name} p90")
    for k, r in enumerate(rows):
        if targets.get(r["label"]) is not None:
            ax.hlines(targets[r["label"]], k - 0.45, k + 0.45, colors="red", linestyles="--",
                      label="target (median)" if k == 0 else None)  # fmt: skip
    ax.set_xticks(x, labels)
    ax.set_yscale("log")
    ax.set_ylabel("time per frame [ms]")
    ax.set_title("udel_gore stereo 10 Hz replay, 1 px noise", fontsize=9)
    ax.legend(fontsize=7)
    return save_figure(fig, path)


def main(argv=None):
    parser = script_parser(__doc__, "folder for the table (md, csv) and the PNG")
    parser.add_argument("--trajectory", type=Path, help="TUM trajectory to replay (default: the shared "
                        "trajectories/udel_gore.txt)")  # fmt: skip
    parser.add_argument("--duration", type=float, help="replayed seconds (default: the whole trajectory, 172 s)")
    parser.add_argument("--landmarks", type=int, default=125, help="tracked landmarks per frame (default 125)")
    parser.add_argument("--rate", type=float, default=10.0, help="stereo frame rate [Hz] (default 10)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--peer", default="gtsam-inc-fls-smart", help="peer back end of benchmarks/backends.py run "
                        "on the same stream ('none' to skip; default gtsam-inc-fls-smart)")  # fmt: skip
    parser.add_argument("--align", default="posyaw", help="ATE alignment: se3, sim3, posyaw, none")
    parser.add_argument("--stream", type=Path, help="use this existing stream instead of simulating one")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    args = parser.parse_args(argv)
    import backends  # benchmarks/backends.py: the back-end registry and its measure()

    if args.peer != "none" and args.peer not in backends.BACKENDS:
        parser.error(f"unknown peer {args.peer!r}: expected one of {', '.join(backends.BACKENDS)} or none")
    runs = list(RUNS) + ([(args.peer, args.peer, {"covariance": True}, None)] if args.peer != "none" else [])
    targets = {label: target for label, _, _, target in runs}
    trajectory = args.trajectory or default_trajectory()
    with tempfile.TemporaryDirectory(prefix="slamlens-msckf-udel-") as work:
        stream = args.stream
        if stream is None:
            stream = Path(work) / "stream"
            counts = simulate(stream, trajectory, args.duration, args.landmarks, args.rate, args.seed, not args.quiet)
        else:
            counts = None
        rows = []
        for label, name, settings, _ in tqdm(runs, desc="runs", unit="run", disable=args.quiet):
            rows.append(measure_run(backends, label, name, settings, stream, Path(work) / f"run-{len(rows)}",
                                    args.align))  # fmt: skip
    if counts:
        source = (f"{trajectory.name} replayed stereo at {args.rate:g} Hz, 1 px noise, seed {args.seed}: "
                  f"{counts['frames']} frames, {counts['observations'] / max(counts['frames'], 1):.0f} tracked "
                  f"landmarks per frame on average")  # fmt: skip
    else:
        source = f"stream {args.stream}"
    comments = [f"{source}. Engine = C++ engine time per frame (the targets' measure); per frame = the whole call "
                f"from Python (peer: adapter + update() + estimate with covariance), used for the ratios (medians over "
                f"the frames both runs completed). "
                f"ATE aligned {args.align}. Single-threaded."]  # fmt: skip
    markdown = write_table(args.out, "msckf_udel_gore", HEADER, table_rows(rows, targets, args.peer), comments)
    plot(rows, targets, args.out / "msckf_udel_gore.png")
    print(markdown)
    for r in rows:
        if r["status"] != "ok":
            print(f"{r['label']}: {r['message']}", file=sys.stderr)
    print(f"written: {args.out / 'msckf_udel_gore.md'}, .csv, .png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
