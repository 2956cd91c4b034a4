"""``slamlens evaluate``: trajectory and consistency metrics with evo-like command lines.

    slamlens evaluate ate   --ref GT --est EST [--align se3|sim3|posyaw|none] [--max-diff S]
    slamlens evaluate rpe   --ref GT --est EST [--delta M] [--align ...]
    slamlens evaluate drift --ref GT --est EST... [--step 5] [--align ...]
    slamlens evaluate nees  RUN_DIR... [--ref GT] [--max-final-error 100] [--last 10]
    slamlens evaluate tracking STREAM [--rendered EUROC_DIR] [--outlier-px 3]

Every metric takes ``--json`` (machine-readable summary on stdout), ``--plot DIR`` (PNG figures) and
``--save_results DIR`` (Markdown summary and CSV series). GT and EST are TUM files, states CSVs or run folders
(``--ref`` may be omitted when EST is a run folder holding ground truth).
"""

import json
from pathlib import Path

import numpy as np

from slamlens.eval import ALIGNMENTS

MARKDOWN_MAX_ROWS = 100
NEES_LABELS = {"position": "NEES position", "orientation": "NEES orientation", "pose": "NEES pose"}


def register(subparsers):
    parser = subparsers.add_parser("evaluate", help="ATE, RPE, drift and NEES of estimated trajectories")
    metrics = parser.add_subparsers(dest="metric", metavar="METRIC", required=True)

    ate = metrics.add_parser("ate", help="absolute trajectory error after alignment (P1 Table I)")
    _trajectory_arguments(ate, default_align="se3")
    ate.set_defaults(func=run_ate)

    rpe = metrics.add_parser("rpe", help="relative pose error over segments of the reference path")
    _trajectory_arguments(rpe, default_align="none")
    rpe.add_argument("--delta", type=float, default=1.0, help="segment length along the reference [m]")
    rpe.set_defaults(func=run_rpe)

    drift = metrics.add_parser("drift", help="drift against distance travelled (P1 Fig. 1)")
    _trajectory_arguments(drift, default_align="se3", many=True)
    drift.add_argument("--step", type=float, default=5.0, help="sampling distance along the reference [m]")
    drift.set_defaults(func=run_drift)

    nees = metrics.add_parser("nees", help="NEES and RMSE over Monte Carlo runs (P2 eqs. 26-27)")
    nees.add_argument("runs", nargs="+", metavar="RUN_DIR", help="run folders of one estimator")
    nees.add_argument("--ref", help="ground truth (default: each run's own)")
    nees.add_argument("--max-diff", type=float, default=0.01, help="max. timestamp difference [s]")
    nees.add_argument("--max-final-error", type=float, default=100.0,
                      help="runs whose final position error exceeds this [m] are not successful (P2: 100)")
    nees.add_argument("--last", type=float, default=10.0, help="average the series over the last S seconds")
    _output_arguments(nees)
    nees.set_defaults(func=run_nees)

    tracking = metrics.add_parser("tracking", help="front-end tracking statistics of a stream (and its pixel "
                                  "errors against the truth when it came from a rendered folder)")  # fmt: skip
    tracking.add_argument("stream", help="measurement stream written by `slamlens frontend`")
    tracking.add_argument("--rendered", metavar="EUROC_DIR",
                          help="the rendered EuRoC folder the stream came from (render.yaml): true projections")
    tracking.add_argument("--outlier-px", type=float, default=3.0, help="error above which an observation is "
                          "an outlier [px]")  # fmt: skip
    tracking.add_argument("--json", action="store_true", help="print the statistics as JSON")
    tracking.set_defaults(func=run_tracking)


def _trajectory_arguments(parser, default_align, many=False):
    parser.add_argument("--ref", help="reference (ground truth): TUM file, states CSV or run folder")
    parser.add_argument("--est", required=True, nargs="+" if many else None, help="estimate(s): same formats")
    parser.add_argument("--align", choices=ALIGNMENTS, default=default_align, help="alignment of the estimate")
    parser.add_argument("--max-diff", type=float, default=0.01, help="max. timestamp difference [s] (evo: 0.01)")
    _output_arguments(parser)


def _output_arguments(parser):
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.add_argument("--plot", metavar="DIR", help="write PNG figures into DIR")
    parser.add_argument("--save_results", metavar="DIR", help="write a Markdown summary and CSV series into DIR")


def _emit(args, summary, lines, header, rows):
    """Print the summary (JSON or text); with --save_results write ``<metric>.md`` (the summary, and the
    per-sample table when it is short) and ``<metric>.csv`` (every sample)."""
    print(json.dumps(summary, indent=2) if args.json else "\n".join(lines))
    if args.save_results:
        from slamlens.io.tables import csv_text, markdown_table, write_text

        folder = Path(args.save_results)
        text = f"# slamlens evaluate {args.metric}\n\n" + markdown_table(
            ["quantity", "value"], [[k, v] for k, v in _flatten(summary).items()])  # fmt: skip
        if len(rows) <= MARKDOWN_MAX_ROWS:
            text += "\n" + markdown_table(header, rows)
        write_text(folder / f"{args.metric}.md", text)
        write_text(folder / f"{args.metric}.csv", csv_text(header, rows, digits=10))
    return 0


def _columns_to_rows(columns):
    return np.column_stack(columns).tolist()


def _flatten(data, prefix=""):
    out = {}
    for key, value in data.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flatten(value, name + "."))
        elif not isinstance(value, list) or len(value) <= 3:
            out[name] = value
    return out


def _plot_dir(args):
    return Path(args.plot) if args.plot else None


def run_ate(args):
    from slamlens.eval import absolute_trajectory_error
    from slamlens.eval.inputs import load_reference, load_trajectory

    result = absolute_trajectory_error(load_reference(args.ref, args.est), load_trajectory(args.est), args.align,
                                       args.max_diff)  # fmt: skip
    if _plot_dir(args):
        from slamlens.eval.plots import plot_ate

        plot_ate(result, _plot_dir(args) / "ate.png")
    e = result.errors
    if e.rotation_deg is None:
        from slamlens.eval.ate import NO_ORIENTATION

        lines = [f"ATE ({args.align} alignment of positions, {e.t.size} positions): translation RMSE "
                 f"{result.translation_rmse_m:.4f} m; no rotation error: {NO_ORIENTATION}"]  # fmt: skip
        return _emit(args, result.to_dict(), lines, ["t", "translation_m"], _columns_to_rows([e.t, e.translation_m]))
    lines = [f"ATE ({args.align} alignment, {e.t.size} poses): "
             f"translation RMSE {result.translation_rmse_m:.4f} m, rotation RMSE {result.rotation_rmse_deg:.3f} deg"]
    return _emit(args, result.to_dict(), lines, ["t", "translation_m", "rotation_deg"],
                 _columns_to_rows([e.t, e.translation_m, e.rotation_deg]))


def run_rpe(args):
    from slamlens.eval import relative_pose_error
    from slamlens.eval.inputs import load_reference, load_trajectory

    result = relative_pose_error(load_reference(args.ref, args.est), load_trajectory(args.est), args.delta,
                                 args.align, args.max_diff)  # fmt: skip
    if _plot_dir(args):
        from slamlens.eval.plots import plot_rpe

        plot_rpe(result, _plot_dir(args) / "rpe.png")
    lines = [f"RPE per {args.delta:g} m ({result.pairs.shape[0]} segments): translation RMSE "
             f"{result.translation_rmse_m:.4f} m ({result.translation_percent:.2f} % of distance), "
             f"rotation RMSE {result.rotation_rmse_deg:.3f} deg"]  # fmt: skip
    return _emit(args, result.to_dict(), lines, ["segment_length_m", "translation_m", "rotation_deg"],
                 _columns_to_rows([result.segment_length_m, result.translation_m, result.rotation_deg]))


def run_drift(args):
    from slamlens.eval import drift_vs_distance
    from slamlens.eval.inputs import load_reference, load_trajectory

    results = {}
    for est in args.est:
        label = Path(est).stem if Path(est).is_file() else Path(est).name
        label = str(est) if label in results else label  # two estimates with the same file name
        results[label] = drift_vs_distance(load_reference(args.ref, est), load_trajectory(est), args.step, args.align,
                                           args.max_diff)  # fmt: skip
    if _plot_dir(args):
        from slamlens.eval.plots import plot_drift

        plot_drift(results, _plot_dir(args) / "drift.png")
    lines = []
    for label, r in results.items():
        samples = ", ".join(f"{d:.0f} m: {e:.3f}" for d, e in zip(r.distance_m, r.translation_m))
        lines.append(f"{label} drift [m] every {args.step:g} m ({args.align}): {samples}")
    summary = {label: r.to_dict() for label, r in results.items()}
    rows = [[label, s["distance_m"], s["translation_m"], s["rotation_deg"]] for label, r in summary.items()
            for s in r["samples"]]  # fmt: skip
    return _emit(args, summary, lines, ["estimate", "distance_m", "translation_m", "rotation_deg"], rows)


def run_nees(args):
    from slamlens.eval import monte_carlo_from_dirs

    result = monte_carlo_from_dirs(args.runs, args.ref, args.max_diff, args.max_final_error)
    summary = result.summary(args.last)
    if _plot_dir(args):
        from slamlens.eval.plots import plot_nees, plot_rmse

        plot_nees(result, _plot_dir(args) / "nees.png")
        plot_rmse(result, _plot_dir(args) / "rmse.png")
    lines = [f"{result.successful} of {result.runs} runs successful; chart(s) {', '.join(result.charts)}; "
             f"averages over the last {args.last:g} s:"]
    for name, label in NEES_LABELS.items():
        low, high = result.band[name]
        lines.append(f"  {label:<17} {summary[f'nees_{name}']:10.3f}   (95 % band [{low:.3f}, {high:.3f}])")
    for name in result.rmse:
        unit = "deg" if name == "orientation" else ""
        lines.append(f"  RMSE {name:<12} {summary[f'rmse_{name}']:10.4g} {unit}")
    for directory, reason in result.excluded:
        lines.append(f"  excluded {directory}: {reason}")
    # Reports give angles in degrees (DESIGN.md Sec. 3); the series are radians inside.
    rmse = {(f"{k}_deg" if k == "orientation" else k): (np.degrees(v) if k == "orientation" else v)
            for k, v in result.rmse.items()}  # fmt: skip
    header = ["t"] + [f"nees_{k}" for k in result.nees] + [f"rmse_{k}" for k in rmse]
    columns = [result.t, *result.nees.values(), *rmse.values()]
    return _emit(args, summary, lines, header, _columns_to_rows(columns))


def run_tracking(args):
    from slamlens.eval.track_accuracy import tracking_statistics

    stats = tracking_statistics(args.stream, args.rendered, outlier_px=args.outlier_px)
    if args.json:
        print(json.dumps(stats, indent=2))
    else:
        for key, value in stats.items():
            print(f"{key:28s} {value:.3f}" if isinstance(value, float) else f"{key:28s} {value}")
    return 0
