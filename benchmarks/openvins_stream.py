"""Our estimators on OpenVINS's own simulator stream, beside OpenVINS's MSCKF on the same measurements (issue 19).

The stream (``openvins_sim/udel_gore_seed5`` of the shared data: udel_gore, stereo 10 Hz, 400 Hz IMU, 100 features
per camera, 1 px, measurement seed 5) comes with OpenVINS's trajectory, its CPU seconds per update and its
NEES (``openvins_msckf_*``: 11 clones, FEJ, initialized from the true state). Each run here starts from the
stream's ``initial_state.yaml`` (the true state with OpenVINS's initial sigmas) and is scored like OpenVINS:
position / rotation RMSE after posyaw alignment against ``groundtruth.txt``, whole-run NEES (the mean over every
frame of the newest state's NEES, position 3 dof, orientation 3, pose 6), and CPU milliseconds per update
(``time.thread_time`` around each frame's one call into the engine, IMU and observation conversion included;
OpenVINS: its ``update_cpu_s``). Ratios are to OpenVINS's numbers from the folder; both are CPU times, ours
measured in this run, OpenVINS's on the shared 2-core machine it was exported on. Times are never asserted.

Run: .venv/bin/python benchmarks/openvins_stream.py --out results/benchmarks/openvins_stream
     [--runs fej-msckf msckf "msckf n=11:msckf:window=11"] [--all-presets] [--data FOLDER] [--batch-frames N]
A run is ``preset`` or ``label:preset:key=value,key=value``. Outputs in ``--out``: openvins_stream.md and .csv.
``batch`` smooths the whole run at every frame, so its time grows with the square of the frames (100 frames:
5 CPU-s, 200: 15 CPU-s, all 1702: about 18 CPU-min); it runs on the first ``--batch-frames`` frames (600), with
OpenVINS's numbers over the same stretch in a row of their own.
"""

import shlex
import sys
import tempfile
from pathlib import Path

from bench_common import cell, script_parser, write_table  # first: BLAS

import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

from slamlens.datasets.paths import shared_data_dir  # noqa: E402
from slamlens.estimators.presets import PRESETS  # noqa: E402
from slamlens.estimators.runner import run_stream  # noqa: E402
from slamlens.eval import absolute_trajectory_error, monte_carlo_from_dirs  # noqa: E402
from slamlens.eval.association import subset  # noqa: E402
from slamlens.io.csv_table import columns, read_table, TableSpec  # noqa: E402
from slamlens.io.run_output import read_run_output  # noqa: E402
from slamlens.io.tum import read_tum  # noqa: E402

DEFAULT_RUNS = ("fej-msckf", "msckf", "msckf n=11:msckf:window=11")
HEADER = ["run", "frames", "RMSE pos [m]", "RMSE rot [deg]", "NEES pos", "NEES ori", "NEES pose", "NEES in band",
          "CPU median [ms]", "CPU mean [ms]", "CPU / OpenVINS", "RMSE / OpenVINS", "status"]  # fmt: skip
NEES_SPEC = TableSpec(tuple(columns("t,nees_pos,nees_rot,nees_pose,err_pos_m,err_rot_deg,clones")))
TIMES_SPEC = TableSpec(tuple(columns("frame:int,t,update_wall_s,update_cpu_s,imu_feed_wall_s")))


def default_data():
    return shared_data_dir() / "openvins_sim" / "udel_gore_seed5"


def parse_run(text):
    """``preset`` or ``label:preset:k=v,k=v`` -> (label, preset, overrides)."""
    parts = text.split(":")
    if len(parts) == 1:
        return text, text, []
    if len(parts) != 3:
        raise ValueError(f"run {text!r}: expected 'preset' or 'label:preset:key=value,...'")
    return parts[0], parts[1], [kv for kv in parts[2].split(",") if kv]


def openvins_row(data, reference, max_frames=None):
    """OpenVINS's numbers from the folder, scored like ours (over its first ``max_frames`` updates if given)."""
    est = read_tum(data / "openvins_msckf_trajectory.txt")
    nees = read_table(data / "openvins_msckf_nees.csv", NEES_SPEC)
    cpu = read_table(data / "openvins_msckf_update_times.csv", TIMES_SPEC)["update_cpu_s"] * 1e3
    label = "OpenVINS MSCKF (from the folder)"
    if max_frames is not None:
        est = subset(est, slice(0, max_frames))
        nees = {k: v[:max_frames] for k, v in nees.items()}
        cpu = cpu[:max_frames]
        label = f"OpenVINS MSCKF, first {len(est.t)} frames"
    ate = absolute_trajectory_error(reference, est, "posyaw")
    return {"label": label, "frames": len(est.t), "rmse_m": ate.translation_rmse_m,
            "rmse_deg": ate.rotation_rmse_deg, "nees": [float(np.mean(nees[k])) for k in
                                                        ("nees_pos", "nees_rot", "nees_pose")],
            "cpu_median_ms": float(np.median(cpu)), "cpu_mean_ms": float(np.mean(cpu)), "status": "ok"}  # fmt: skip


def our_row(label, preset, overrides, stream_dir, out_dir, reference, progress, max_frames=None):
    """One preset on the stream (its first ``max_frames`` frames if given): the run folder in ``out_dir``, scored."""
    result = run_stream(stream_dir, out_dir, preset, overrides, progress=progress, max_frames=max_frames)
    run = read_run_output(out_dir)
    row = {"label": label, "frames": result.frames, "status": "ok" if not result.failure else result.failure}
    cpu = np.asarray(run.timing.get("per_frame_cpu_seconds", []), dtype=float)[1:] * 1e3  # frame 0: no update
    row["cpu_median_ms"] = float(np.median(cpu)) if cpu.size else None
    row["cpu_mean_ms"] = float(np.mean(cpu)) if cpu.size else None
    row["rmse_m"] = row["rmse_deg"] = None
    row["nees"] = [None] * 3
    row["in_band"] = None
    if run.states is not None and len(run.states.t_ns) > 1 and not result.failure:
        ate = absolute_trajectory_error(reference, run.trajectory, "posyaw")
        row["rmse_m"], row["rmse_deg"] = ate.translation_rmse_m, ate.rotation_rmse_deg
        mc = monte_carlo_from_dirs([out_dir])
        summary = mc.summary(last_seconds=float(mc.t[-1]) + 1.0)  # the whole run, as OpenVINS's
        row["nees"] = [summary[f"nees_{k}"] for k in ("position", "orientation", "pose")]
        bands = [summary[f"nees_{k}_band95"] for k in ("position", "orientation", "pose")]
        row["in_band"] = "yes" if all(lo <= v <= hi for v, (lo, hi) in zip(row["nees"], bands)) else "no"
    return row


def table_rows(rows, openvins):
    """Table rows: OpenVINS first, then ours; a row with its own ``peer`` (a shorter stretch) is compared to it."""
    out = []
    for r in [openvins, *rows]:
        peer = r.get("peer", openvins)
        ratio_cpu = r["cpu_median_ms"] / peer["cpu_median_ms"] if r.get("cpu_median_ms") else None
        ratio_rmse = r["rmse_m"] / peer["rmse_m"] if r.get("rmse_m") else None
        out.append([r["label"], r["frames"], cell(r["rmse_m"], 4), cell(r["rmse_deg"], 3),
                    *[cell(v, 2) for v in r["nees"]], r.get("in_band"), cell(r["cpu_median_ms"], 2),
                    cell(r["cpu_mean_ms"], 2), cell(ratio_cpu, 3), cell(ratio_rmse, 2), r["status"]])  # fmt: skip
    return out


def main(argv=None):
    parser = script_parser(__doc__, "folder for openvins_stream.md and .csv")
    parser.add_argument("--data", type=Path, help="the OpenVINS folder (default: the shared "
                        "openvins_sim/udel_gore_seed5)")  # fmt: skip
    parser.add_argument("--runs", nargs="+", default=list(DEFAULT_RUNS), help="runs: 'preset' or "
                        "'label:preset:key=value,...'")  # fmt: skip
    parser.add_argument("--all-presets", action="store_true", help="run every preset (the results table)")
    parser.add_argument("--batch-frames", type=int, default=600, help="frames the batch preset runs on "
                        "(its time grows with their square; default 600)")  # fmt: skip
    parser.add_argument("--keep", type=Path, help="keep the run folders here (default: a temporary folder)")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    args = parser.parse_args(argv)
    data = args.data or default_data()
    stream_dir = data / "stream"
    runs = [parse_run(r) for r in (list(PRESETS) if args.all_presets else args.runs)]
    for _, preset, _ in runs:
        if preset not in PRESETS:
            parser.error(f"unknown preset {preset!r}: expected one of {', '.join(PRESETS)}")
    reference = read_tum(stream_dir / "groundtruth.txt")
    openvins = openvins_row(data, reference)
    with tempfile.TemporaryDirectory(prefix="slamlens-openvins-") as work:
        root = args.keep or Path(work)
        rows = []
        for label, preset, overrides in tqdm(runs, desc="runs", unit="run", disable=args.quiet):
            short = preset == "batch" and args.batch_frames < openvins["frames"]
            max_frames = args.batch_frames if short else None
            if short:
                label = f"{label}, first {max_frames} frames"
            rows.append(our_row(label, preset, overrides, stream_dir, root / label.replace(" ", "_").replace("=", "")
                                .replace(",", ""), reference, not args.quiet, max_frames))  # fmt: skip
            if short:
                peer = openvins_row(data, reference, max_frames)
                peer["peer"] = rows[-1]["peer"] = peer
                rows.insert(len(rows) - 1, peer)
    command = "benchmarks/openvins_stream.py " + shlex.join(sys.argv[1:] if argv is None else argv)
    comments = [f"OpenVINS's stream {data.name} ({openvins['frames']} frames): RMSE after posyaw alignment, "
                "whole-run NEES (95 % band of one run: 3 dof [0.216, 9.35], 6 dof [1.24, 14.45]), CPU per update "
                "(ours: thread CPU of each frame's engine call; OpenVINS: update_cpu_s from the folder).",
                f"batch runs on the first {args.batch_frames} frames (its per-frame smoothing of the whole run grows "
                "with the square of the frames: about 18 CPU-min for all of them), beside OpenVINS over the same "
                "frames; its ratios are to that row.",
                f"Command: {command}"]  # fmt: skip
    markdown = write_table(args.out, "openvins_stream", HEADER, table_rows(rows, openvins), comments)
    print(markdown)
    return 0


if __name__ == "__main__":
    sys.exit(main())
