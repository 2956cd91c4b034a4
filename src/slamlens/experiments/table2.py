"""P2 Table 2 and Figs. 2-4: the torus Monte Carlo (P2 "Simulation Setup"), NEES and RMSE over runs.

Each run is one simulated torus stream (its own seed: trajectory noise, IMU noise, landmarks, prior); every
estimator runs on every stream. Only successful runs count (status ok and final position error <= 100 m, P2),
and the table shows how many. NEES (P2 eq. 26) and RMSE (eq. 27) are averaged over the last 10 s.

- Table 2: GTSAM's Inc. FLS, Batch FLS and iSAM2 (the paper's three peers), slamlens' RI-FLS, and beside them
  slamlens' own FLS, FEJ-FLS (first-estimate Jacobians, not in P2) and batch and the RI-FLS variants.
- Fig. 2: pose NEES history of the four estimators of P2 Table 2 (and ours). Fig. 3: RMSE per axis of
  position, orientation, gyro and accelerometer bias. Fig. 4: pose NEES of the RI-FLS variants.
"""

from pathlib import Path

from slamlens.eval import monte_carlo_from_dirs
from slamlens.experiments.estimators import peer, preset
from slamlens.experiments.execution import Session
from slamlens.experiments.figures import plot_nees_histories, plot_rmse_per_axis
from slamlens.experiments.metrics import count_text
from slamlens.experiments.report import REPORT_NOTE, made_by, row_report, size_notes
from slamlens.experiments.streams import torus_spec
from slamlens.experiments.tables import Table, read_published, with_published, write_table

MAX_FINAL_POSITION_ERROR_M = 100.0  # P2: "error in position <= 100 m at the end"
LAST_SECONDS = 10.0  # P2 Table 2: NEES averaged over the last 10 s

# The GTSAM peers query their 15x15 marginal at every PEER_COVARIANCE_EVERY-th frame and the last (2 Hz at the
# torus' 10 Hz; the states stay every frame). At every frame the joint marginal took 10.1 of Inc. FLS' 27.8 CPU
# seconds on a 300 s torus, 15.2 of Batch FLS' 44.5 (process CPU time). The last-10 s NEES (and RMSE,
# computed at the same epochs by slamlens.eval.monte_carlo) is then the mean over 21 of the window's 101 frames,
# the same window sampled: on that single 300 s run it moved by 0.2 / 1.7 / 0.4 % (Inc. FLS, position /
# orientation / pose) and 0.1 / 0.9 / 0.1 % (Batch FLS); the 100-run average is smoother still. Figs. 2-4 draw
# those frames.
PEER_COVARIANCE_EVERY = 5
ESTIMATORS = [
    peer("Inc. FLS", "gtsam-inc-fls", covariance_every=PEER_COVARIANCE_EVERY),
    peer("Batch FLS", "gtsam-batch-fls", covariance_every=PEER_COVARIANCE_EVERY),
    peer("iSAM2", "gtsam-isam2", covariance_every=PEER_COVARIANCE_EVERY),
    preset("RI-FLS", "ri-fls"),
    preset("FLS (slamlens)", "fls", note="slamlens' traditional-chart FLS"),
    preset("FEJ-FLS (slamlens)", "fej-fls", note="traditional chart with first-estimate Jacobians and Forster's "
           "body-frame IMU error; not in P2"),
    # Full batch smoothing re-solves the whole run every frame: O(n) per frame (banded, solve/ordering.hpp), so
    # the run costs grow with the square of its length (measured single-threaded CPU time: 11.7 s for a 30 s
    # torus, 1491 s = 25 min for P2's 300 s, on a loaded machine): it runs on the first 5 streams only.
    preset("Batch (slamlens)", "batch", note="slamlens' full batch smoother, on the first streams only",
           max_runs=5),
    preset("RI-FLS exact", "ri-fls", "imu_jacobians=exact", note="exact IMU Jacobians instead of eq. 25"),
    preset("RI-FLS smart", "ri-fls", "landmarks=smart", note="smart residuals: landmarks eliminated in every update"),
]
FIG2 = ("Inc. FLS", "Batch FLS", "iSAM2", "RI-FLS", "FLS (slamlens)", "FEJ-FLS (slamlens)", "Batch (slamlens)")
FIG4 = ("RI-FLS", "RI-FLS exact", "RI-FLS smart")

FULL = {"runs": 100, "duration": 300.0, "landmarks": 40}
QUICK = {"runs": 2, "duration": 8.0, "landmarks": 30}
COLUMNS = ["estimator", "successful runs", "position", "orientation", "pose", "rmse position [m]",
           "rmse orientation [deg]", "report"]  # fmt: skip


def _monte_carlo(records):
    """MonteCarloResult of an estimator's runs, or (None, reason) when no run is successful."""
    dirs = [r.run_dir for r in records if r.status != "error"]  # a crashed run has no run.json: unsuccessful
    if not dirs:
        return None, "every run crashed"
    try:
        return monte_carlo_from_dirs(dirs, max_final_position_error=MAX_FINAL_POSITION_ERROR_M), ""
    except ValueError as exc:  # no successful run, or a covariance that is not positive definite
        return None, str(exc)


def _row(entry, mc, reason, available, report):
    runs = entry.runs(available)
    if mc is None:
        return [entry.label, count_text(0, runs), None, None, None, None, None, report], f"{entry.label}: {reason}"
    s = mc.summary(last_seconds=LAST_SECONDS)
    row = [entry.label, count_text(mc.successful, runs), s["nees_position"], s["nees_orientation"], s["nees_pose"],
           s["rmse_position"], s["rmse_orientation"], report]  # fmt: skip
    return row, None


def _table(results, runs, reports):
    rows, notes = [["Reference", "", 3.0, 3.0, 6.0, None, None, None]], []
    for entry in ESTIMATORS:
        if not entry.implemented:
            rows.append([entry.label, "not implemented", None, None, None, None, None, None])
            notes.append(f"{entry.label}: not implemented ({entry.note})")
            continue
        row, why = _row(entry, *results[entry.label], runs, reports[entry.label])
        rows.append(row)
        notes += [why] if why else []
        notes += [f"{entry.label}: {entry.note}"] if entry.note else []
    bands = {mc.successful: mc.band for mc, _ in results.values() if mc is not None}
    for n, band in sorted(bands.items()):
        notes.append(f"95 % NEES band for {n} successful runs: position/orientation "
                     f"[{band['position'][0]:.2f}, {band['position'][1]:.2f}], pose "
                     f"[{band['pose'][0]:.2f}, {band['pose'][1]:.2f}]")  # fmt: skip
    return Table(COLUMNS, rows, notes)


def _figures(out, results, quick):
    ok = {label: mc for label, (mc, _) in results.items() if mc is not None}
    suffix = " (QUICK)" if quick else ""
    written = []
    fig2 = {k: ok[k] for k in FIG2 if k in ok}
    if fig2:
        written.append(plot_nees_histories(fig2, out / "fig2.png", "P2 Fig. 2: pose NEES over runs" + suffix))
        written.append(plot_rmse_per_axis(fig2, out / "fig3.png", "P2 Fig. 3: RMSE over runs per axis" + suffix))
    fig4 = {k: ok[k] for k in FIG4 if k in ok}
    if fig4:
        missing = [k for k in FIG4 if k not in ok]
        title = "P2 Fig. 4: pose NEES of RI-FLS variants" + suffix
        if missing:
            title += f" ({', '.join(missing)}: not implemented or no successful run)"
        written.append(plot_nees_histories(fig4, out / "fig4.png", title))
    return written


def reproduce(options):
    """Run P2 Table 2 (and Figs. 2-4); returns the paths written."""
    sizes = options.sizes(FULL, QUICK)
    runs = sizes["runs"]
    stream_specs = [torus_spec(seed, duration=float(sizes["duration"]), target_per_frame=sizes["landmarks"])
                    for seed in range(runs)]  # fmt: skip
    implemented = [e for e in ESTIMATORS if e.implemented]
    with Session(options) as session:
        dirs = session.streams(stream_specs)
        owners = [e for e in implemented for _ in range(e.runs(runs))]
        specs = [e.spec(d, s.seed) for e in implemented for d, s in list(zip(dirs, stream_specs))[:e.runs(runs)]]
        records = session.runs(specs)
    out = Path(options.out)
    mine = {e.label: [r for r, o in zip(records, owners) if o is e] for e in implemented}
    results = {label: _monte_carlo(group) for label, group in mine.items()}
    reports = {label: row_report(out, f"table2 {label}", f"P2 Table 2: {label}, simulated torus runs", group)
               for label, group in mine.items()}  # fmt: skip
    ours = _table(results, runs, reports)
    ours.notes = size_notes(options, runs=runs, duration_s=sizes["duration"], landmarks_per_frame=sizes["landmarks"]) + [
        f"NEES (P2 eq. 26) averaged over the last {LAST_SECONDS:g} s (expected 3, 3, 6); RMSE (eq. 27) likewise",
        f"successful = status ok and final position error <= {MAX_FINAL_POSITION_ERROR_M:g} m; only those count",
        "Inc. FLS, Batch FLS, iSAM2 = GTSAM 4.3's IncrementalFixedLagSmoother, BatchFixedLagSmoother, ISAM2 "
        "(slamlens.peers); the other rows are presets of slamlens' engine",
        f"the GTSAM peers' covariances are queried at every {PEER_COVARIANCE_EVERY}th frame and the last (their "
        "states at every frame), so their NEES and RMSE averages and histories use those frames of the same "
        "window; slamlens' rows use every frame",
        REPORT_NOTE,
    ] + ours.notes  # fmt: skip
    table = with_published(ours, read_published("p2_table2_nees"), ["estimator"])
    title = f"P2 Table 2: NEES averaged over the last {LAST_SECONDS:g} s, {runs} simulated torus runs" + (
        " (QUICK)" if options.quick else "")  # fmt: skip
    provenance = made_by(options, [s.seed for s in stream_specs], records)
    written = list(write_table(out, "table2", title, table, provenance))
    return written + _figures(out, results, options.quick)
