"""P2 Table 3: the FLS variants on replayed EuRoC trajectories, mean ATE RMS [m] over 3 runs.

P2 runs monocular VIO on the real EuRoC sequences with smart factors and a 1 s horizon. Here each ground truth
of the shared data is replayed (slamlens.sim.euroc_replay, mono, synthetic ADIS16448 IMU) with 3 seeds.
As in P2 ("all methods use smart factors to deal with degenerate landmarks"), every row uses smart factors:
GTSAM's SmartProjectionPoseFactor for Inc. FLS, the engine's ``landmarks=smart`` for slamlens' rows. ATE after
4-DOF (position + yaw) alignment, the alignment Zhang and Scaramuzza (2018, P2's ATE reference) recommend for VIO.
"""

from pathlib import Path

from slamlens.experiments.estimators import peer, preset
from slamlens.experiments.execution import Session, run_ok
from slamlens.experiments.metrics import count_text, mean_or_none, run_ate
from slamlens.experiments.report import REPORT_NOTE, made_by, row_report, size_notes
from slamlens.experiments.sequences import euroc_sequences, flight_window, select
from slamlens.experiments.streams import replay_spec
from slamlens.experiments.tables import Table, read_published, with_published, write_table

# GTSAM's smart factors enter after 5 frames here, not the peers' default 3: on these 20 Hz mono replays a 3-view
# track spans 0.1 s of near-parallel rays, and the Hessians of such factors make GTSAM's Cholesky stop with
# IndeterminantLinearSystemException (also with a 2 s lag, so not its marginalization). The measured failure
# counts with 3 and 5 views, and the relinearization threshold that was tried, are in results/README.md (table3).
PEER_MIN_TRACK_LENGTH = 5
ESTIMATORS = [
    peer("Inc. FLS", "gtsam-inc-fls", landmarks="smart", min_track_length=PEER_MIN_TRACK_LENGTH),
    preset("RI-FLS", "ri-fls", "landmarks=smart"),
    preset("RI-FLS with exact Jacobians", "ri-fls", "imu_jacobians=exact", "landmarks=smart"),
    preset("FLS (slamlens)", "fls", "landmarks=smart"),
]
ALIGN = "posyaw"

# Full: each sequence's flight (sequences.flight_window): a monocular VIO sees no parallax while the MAV stands
# on the floor (EuRoC's first 3-45 s and after landing), so from t = 0 most runs fail there (no usable landmark
# for 51 frames; GTSAM's indeterminate linear system): results/table3/table3_from_t0.md.
FULL = {"runs": 3, "start": "flight", "duration": None, "landmarks": 100, "sequences": []}
# Quick: 4 s while the MAV flies (see table1.QUICK), on one Vicon and one Machine Hall sequence.
QUICK = {"runs": 1, "start": 15.0, "duration": 4.0, "landmarks": 30, "sequences": ["V1_02", "MH_01"]}


def _table(out, sequences, runs, records):
    """A row per estimator, a column of mean ATE per sequence (P2's layout), the count of successful runs, and
    per sequence the link to the ``slamlens report`` page of its runs (one page per sequence: a page draws one
    ground truth)."""
    header = ["estimator", "successful runs", *[s.short for s in sequences], "report"]
    rows = []
    per_estimator = len(sequences) * runs
    for k, entry in enumerate(ESTIMATORS):
        mine = records[k * per_estimator:(k + 1) * per_estimator]
        cells, links, ok = [], [], 0
        for j, sequence in enumerate(sequences):
            group = mine[j * runs:(j + 1) * runs]
            ates = [run_ate(r.run_dir, ALIGN).translation_rmse_m for r in group if run_ok(r)]
            ok += len(ates)
            cells.append(mean_or_none(ates))
            links.append(row_report(out, f"table3 {entry.label} {sequence.short}",
                                    f"P2 Table 3: {entry.label} on {sequence.short}", group, text=sequence.short))
        rows.append([entry.label, count_text(ok, per_estimator), *cells, " ".join(filter(None, links)) or None])
    return Table(header, rows)


def _replay_window(sequence, sizes):
    """The replay configuration of one sequence: mono, its flight (or the given start), at most ``duration``."""
    config = {"mono": True, "target_per_frame": sizes["landmarks"]}
    if sizes["start"] == "flight":
        config["start"], flight = flight_window(sequence.groundtruth)
        config["duration"] = flight if sizes["duration"] is None else min(flight, float(sizes["duration"]))
    else:
        config["start"] = float(sizes["start"])
        if sizes["duration"] is not None:
            config["duration"] = float(sizes["duration"])
    return config


def _window_text(config):
    duration = config.get("duration")
    return f"{config['start']:.1f} s + " + ("the rest" if duration is None else f"{duration:.1f} s")


def reproduce(options):
    """Run P2 Table 3; returns the paths written."""
    sizes = options.sizes(FULL, QUICK)
    runs = sizes["runs"]
    sequences = select(euroc_sequences(), sizes["sequences"])
    stream_specs = [replay_spec(s.groundtruth, seed, **_replay_window(s, sizes)) for s in sequences
                    for seed in range(runs)]  # fmt: skip
    with Session(options) as session:
        dirs = session.streams(stream_specs)
        records = session.runs([e.spec(d, s.seed) for e in ESTIMATORS for d, s in zip(dirs, stream_specs)])
    ours = _table(Path(options.out), sequences, runs, records)
    published = read_published("p2_table3_ate")
    missing = [c for c in published.header[1:] if c not in ours.header]
    flights = ", ".join(f"{s.short} {_window_text(spec.settings['config'])}"
                        for s, spec in zip(sequences, stream_specs[::runs]))  # fmt: skip
    ours.notes = size_notes(options, runs=runs, duration_s=sizes["duration"] or "full",
                            landmarks_per_frame=sizes["landmarks"]) + [
        f"replayed window (start + duration after the first ground-truth pose): {flights}"
        + (" -- each sequence's flight, between the stand-stills on the floor (a monocular VIO sees no parallax "
           "there)" if sizes["start"] == "flight" else ""),
        f"mean ATE RMS [m] over the successful runs after {ALIGN} alignment; '-' = no successful run",
        REPORT_NOTE + ", one page per sequence",
        "replayed EuRoC trajectories (simulated mono observations, synthetic IMU); P2 ran on the real images",
        "every row uses smart factors, as in P2: GTSAM's IncrementalFixedLagSmoother with smart projection "
        f"factors (Inc. FLS; a landmark's factor enters after {PEER_MIN_TRACK_LENGTH} frames: shorter mono tracks "
        "made GTSAM's Cholesky fail), the engine's landmarks=smart for the slamlens rows",
    ] + ([f"paper sequences without a ground truth in the shared data: {', '.join(missing)}"] if missing else [])
    table = with_published(ours, published, ["estimator"])
    title = f"P2 Table 3: mean ATE RMS [m] over {runs} runs on replayed EuRoC" + (" (QUICK)" if options.quick else "")
    seeds = [s.seed for s in stream_specs]
    return list(write_table(Path(options.out), "table3", title, table, made_by(options, seeds, records)))
