"""batch against GTSAM's iSAM2 on the same P2 torus stream, in one run: total CPU (every frame plus batch's
final solve), CPU per frame, ATE, and their ratios to iSAM2 (docs/batch.md).

    python benchmarks/batch_vs_isam2.py --torus 60 [--seed 0] [--variants 0,0.1] [--out DIR]
    python benchmarks/batch_vs_isam2.py --stream DIR --variants 0.1

``--variants`` lists batch's relinearize_threshold values to run (0: the full step at every frame, each residual
linearized again and the whole system refactorized; > 0: the incremental step). CPU is process time (not
inflated by other processes on a shared machine); both include the newest state's covariance at every frame. ATE: translation RMSE after position + yaw
alignment of batch's smoothed trajectory and of iSAM2's per-frame estimates.
"""

import argparse
import sys
import tempfile
from pathlib import Path

from bench_common import add_stream_source, stream_source, write_table  # first: pins numpy's BLAS to one thread

from slamlens.experiments.metrics import run_ate
from slamlens.io.run_output import read_run_output

PEER = "gtsam-isam2"
COLUMNS = ("back end", "status", "frames", "total CPU [s]", "CPU / frame [ms]", "final solve [s]", "ATE [m]",
           "CPU / iSAM2", "ATE / iSAM2")  # fmt: skip


def _summary(name, out_dir, align):
    run = read_run_output(out_dir)
    if run.info["status"] == "failed":
        raise RuntimeError(f"{name} failed: {run.info.get('message', '')}")
    if run.info["status"] != "ok":  # e.g. degraded: the health monitor's note, the run itself complete
        print(f"{name}: {run.info['status']}: {run.info.get('message', '')}", file=sys.stderr)
    timing = run.timing
    # iSAM2 times its newest-state marginal apart; batch's frames include theirs.
    per_frame = sum(timing["per_frame_cpu_seconds"]) + sum(timing.get("per_frame_covariance_cpu_seconds") or [0.0])
    final = timing.get("finalize_cpu_seconds", 0.0)
    ate = run_ate(out_dir, align)
    frames = len(timing["per_frame_cpu_seconds"])
    return {"backend": name, "status": run.info["status"], "frames": frames, "total_cpu_s": per_frame + final,
            "cpu_per_frame_ms": 1e3 * per_frame / max(frames, 1), "final_solve_s": final,
            "ate_m": ate.translation_rmse_m}  # fmt: skip


def run_batch(stream, out_dir, threshold, align="posyaw"):
    from slamlens.estimators.runner import run_stream

    run_stream(stream, out_dir, "batch", [f"relinearize_threshold={threshold:g}"], progress=False)
    return _summary(f"batch (relinearize_threshold={threshold:g})", out_dir, align)


def run_isam2(stream, out_dir, align="posyaw"):
    from slamlens.peers import run_peer

    run_peer(PEER, stream, out_dir, {})
    return _summary(PEER, out_dir, align)


def with_ratios(rows):
    ref = next(r for r in rows if r["backend"] == PEER)
    for r in rows:
        r["cpu_ratio"] = r["total_cpu_s"] / ref["total_cpu_s"]
        r["ate_ratio"] = r["ate_m"] / ref["ate_m"]
    return rows


def table_rows(rows):
    return [[r["backend"], r["status"], r["frames"], f"{r['total_cpu_s']:.2f}", f"{r['cpu_per_frame_ms']:.2f}",
             f"{r['final_solve_s']:.2f}", f"{r['ate_m']:.4f}", f"{r['cpu_ratio']:.2f}", f"{r['ate_ratio']:.3f}"]
            for r in rows]  # fmt: skip


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_stream_source(parser)
    parser.add_argument("--variants", default="0.1",
                        help="batch's relinearize_threshold values, comma-separated (default 0.1)")
    parser.add_argument("--out", type=Path, help="write the table here (batch_vs_isam2.md / .csv)")
    args = parser.parse_args(argv)
    thresholds = [float(v) for v in args.variants.split(",") if v.strip()]
    if any(t < 0 for t in thresholds):
        parser.error("--variants: relinearize_threshold values must be >= 0")
    with tempfile.TemporaryDirectory(prefix="slamlens-batch-isam2-") as tmp:
        work = Path(tmp)
        stream, what = stream_source(args, work)
        rows = [run_isam2(stream, work / "isam2")]
        rows += [run_batch(stream, work / f"batch-{t:g}", t) for t in thresholds]
    rows = with_ratios(rows)
    notes = [f"stream: {what}. Total CPU = every frame (batch: with the newest state's covariance) + batch's final "
             f"solve; process time, single-threaded. ATE: translation RMSE, position + yaw alignment."]  # fmt: skip
    text = write_table(args.out, "batch_vs_isam2", COLUMNS, table_rows(rows), notes) if args.out else None
    print(text if text else "\n".join(notes + [" | ".join(COLUMNS)] + [" | ".join(map(str, r)) for r in table_rows(rows)]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
