"""P1 Table I and Fig. 1: the nine estimators of P1 (Sec. VII) on replayed EuRoC trajectories.

Every ground truth in ``<shared data>/euroc/groundtruth`` is replayed with EuRoC's stereo calibration and a
synthetic ADIS16448 IMU (slamlens.sim.euroc_replay), and V1_01_easy once more with its real IMU. Each estimator
runs on each stream; the table gives the RMSE of translation [m] and rotation [deg] after Umeyama SE(3)
alignment (P1 ref. [30]), averaged over the runs, beside P1's numbers. Fig. 1 draws drift against distance
travelled (sampled every 5 m) on Vicon Room 2 (medium), V2_02, as P1 does.
"""

from pathlib import Path

from slamlens.experiments.estimators import preset
from slamlens.experiments.execution import Session, run_ok
from slamlens.experiments.figures import plot_drift_curves
from slamlens.experiments.metrics import count_text, mean_or_none, run_ate, run_drift
from slamlens.experiments.report import REPORT_NOTE, made_by, row_report, size_notes
from slamlens.experiments.sequences import REAL_IMU_SEQUENCE, euroc_sequences, real_imu_file, select
from slamlens.experiments.streams import rendered_flight_spec, replay_spec
from slamlens.experiments.tables import Table, read_published, with_published, write_table

# P1 Table I's columns, in its order.
ESTIMATORS = [
    preset("MSCKF(n=5)", "msckf"),
    preset("iMSCKF(n=5)", "imsckf"),
    preset("OKVIS(n=10;k=5)", "okvis", "window=10", "keyframes=5"),
    preset("OKVIS(n=3;k=5)", "okvis"),
    preset("SWF(n=10)", "swf", "window=10"),
    preset("SWF(n=20)", "swf", "window=20"),
    preset("SWF(n=5)", "swf", "window=5"),
    preset("EKF", "ekf"),
    preset("iEKF", "iekf"),
]
FIG1_SEQUENCE = "V2_02"
VISION_NOTES = {
    "simulated": "replayed EuRoC trajectories (simulated stereo observations, synthetic ADIS16448 IMU), and V1_01 "
                 "with its real IMU; P1 ran on the real images",
    "images": "RENDERED images (slamlens simulate euroc-replay --render: textured room, EuRoC's calibration, "
              "synthetic ADIS16448 IMU) along the real trajectories, from each sequence's stand-still before "
              "take-off (static initialization), through the {tracker} front end; not EuRoC's real images, which "
              "P1 ran on"}
ALIGN = "se3"
VISIONS = ("simulated", "images")  # Options.vision

FULL = {"runs": 1, "start": 0.0, "duration": None, "landmarks": 150, "sequences": [], "drift_step": 5.0}
# Quick: 4 s from 15 s in, when the MAV flies (V1_01 sits on the floor for its first seconds, and the alignment
# of a standing trajectory leaves the rotation free: errors near 180 deg were seen from t = 0).
QUICK = {"runs": 1, "start": 15.0, "duration": 4.0, "landmarks": 30, "sequences": ["V1_01"], "drift_step": 0.5}


def _streams(options, sizes):
    """(sequence label, imu, stream spec) of every replay: synthetic IMU per sequence, real IMU for V1_01.

    ``vision="images"``: each sequence rendered into images (synthetic IMU) from the start of its stand-still
    before take-off, so the estimators start by static initialization, and run through ``options.tracker``."""
    config = {"target_per_frame": sizes["landmarks"], "start": float(sizes["start"])}
    if sizes["duration"] is not None:
        config["duration"] = float(sizes["duration"])
    out = []
    if options.vision == "images":
        for sequence in select(euroc_sequences(), sizes["sequences"]):
            for seed in range(sizes["runs"]):
                out.append((sequence, "synthetic", rendered_flight_spec(sequence, seed, options.tracker,
                                                                        sizes["duration"])))  # fmt: skip
        return out
    for sequence in select(euroc_sequences(), sizes["sequences"]):
        for seed in range(sizes["runs"]):
            out.append((sequence, "synthetic", replay_spec(sequence.groundtruth, seed, **config)))
            if sequence.name == REAL_IMU_SEQUENCE:
                out.append((sequence, "real", replay_spec(sequence.groundtruth, seed, imu_file=real_imu_file(),
                                                          imu="real", **config)))  # fmt: skip
    return out


def _table(out, streams, records):
    """One row per (sequence, IMU, estimator): runs ok, mean translation and rotation RMSE, and the link to the
    ``slamlens report`` page of its runs."""
    groups = {}
    for (sequence, imu, _spec), runs in zip(streams, records):
        for entry, record in zip(ESTIMATORS, runs):
            groups.setdefault((sequence.short, imu, entry.label), []).append(record)
    rows = []
    for (short, imu, label), group in groups.items():
        ates = [run_ate(r.run_dir, ALIGN) for r in group if run_ok(r)]
        report = row_report(out, f"table1 {short} {imu} {label}", f"P1 Table I: {label} on {short} ({imu} IMU)",
                            group)  # fmt: skip
        rows.append([short, imu, label, count_text(len(ates), len(group)),
                     mean_or_none([a.translation_rmse_m for a in ates]),
                     mean_or_none([a.rotation_rmse_deg for a in ates]), report])  # fmt: skip
    return Table(["sequence", "imu", "estimator", "runs ok", "translation_m", "rotation_deg", "report"], rows)


def _layout(table):
    """P1's layout: a row per sequence, a column per estimator, cells "ours (paper)" as "0.14 m, 0.83 deg", each
    followed by the link to its report page."""
    h = table.header
    col = {name: h.index(name) for name in h}

    def cell(row, suffix=""):
        t, r = row[col["translation_m" + suffix]], row[col["rotation_deg" + suffix]]
        return "-" if t is None or r is None else f"{t:.2f} m, {r:.2f} deg"

    by_sequence = {}
    for row in table.rows:
        key = f"{row[col['sequence']]} ({row[col['imu']]} IMU)"
        link = f" {row[col['report']]}" if row[col["report"]] else ""
        by_sequence.setdefault(key, {})[row[col["estimator"]]] = f"{cell(row)} (paper {cell(row, ' (paper)')}){link}"
    labels = [e.label for e in ESTIMATORS]
    rows = [[key, *[cells.get(label, "-") for label in labels]] for key, cells in by_sequence.items()]
    return Table(["sequence", *labels], rows, notes=list(table.notes))


def _fig1(options, streams, records, step):
    """Drift curves of every estimator on the first run of the Fig. 1 sequence (else the first stream)."""
    pick = next((k for k, (s, imu, _) in enumerate(streams) if s.short == FIG1_SEQUENCE and imu == "synthetic"), 0)
    sequence, imu, _ = streams[pick]
    curves = {e.label: run_drift(r.run_dir, step, ALIGN) for e, r in zip(ESTIMATORS, records[pick]) if run_ok(r)}
    if not curves:
        return None
    title = f"P1 Fig. 1: drift vs distance, {sequence.short} ({imu} IMU), sampled every {step:g} m"
    return plot_drift_curves(curves, Path(options.out) / "fig1.png", title)


def reproduce(options):
    """Run P1 Table I (and Fig. 1); returns the paths written."""
    sizes = options.sizes(FULL, QUICK)
    streams = _streams(options, sizes)
    with Session(options) as session:
        dirs = session.streams([spec for _, _, spec in streams])
        specs = [[entry.spec(d, spec.seed) for entry in ESTIMATORS] for d, (_, _, spec) in zip(dirs, streams)]
        flat = session.runs([s for row in specs for s in row])
    n = len(ESTIMATORS)
    records = [flat[k * n:(k + 1) * n] for k in range(len(streams))]
    ours = _table(options.out, streams, records)
    ours.notes = size_notes(options, runs=sizes["runs"], duration_s=sizes["duration"] or "full",
                            landmarks_per_frame=sizes["landmarks"],
                            sequences=", ".join(sorted({s.short for s, _, _ in streams}))) + [
        f"ATE after Umeyama {ALIGN.upper()} alignment, mean over the successful runs; '-' = no successful run",
        REPORT_NOTE,
        VISION_NOTES[options.vision].format(tracker=options.tracker)]  # fmt: skip
    table = with_published(ours, read_published("p1_table1_ate"), ["sequence", "estimator"])
    seeds = [spec.seed for _, _, spec in streams]
    title = "P1 Table I: RMSE of translation [m] and rotation [deg] on EuRoC" + (" (QUICK)" if options.quick else "")
    if options.vision == "images":
        title += f", rendered images, {options.tracker} front end"
    provenance = made_by(options, seeds, flat)
    written = list(write_table(options.out, "table1", title, table, provenance))
    written += write_table(options.out, "table1_layout", title + ", in the paper's layout", _layout(table),
                           provenance)  # fmt: skip
    figure = _fig1(options, streams, records, sizes["drift_step"])
    return written + ([figure] if figure else [])
