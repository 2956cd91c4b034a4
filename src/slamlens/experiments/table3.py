"""P2 Table 3: the FLS variants on replayed EuRoC trajectories, mean ATE RMS [m] over 3 runs.

P2 runs monocular VIO on the real EuRoC sequences with smart factors and a 1 s horizon. Here each ground truth
of the shared data is replayed (slamlens.sim.euroc_replay, mono, synthetic ADIS16448 IMU) with 3 seeds.
As in P2 ("all methods use smart factors to deal with degenerate landmarks"), every row uses smart factors:
GTSAM's SmartProjectionPoseFactor for Inc. FLS, the engine's ``landmarks=smart`` for slamlens' rows. ATE after
4-DOF (position + yaw) alignment, the alignment Zhang and Scaramuzza (2018, P2's ATE reference) recommend for VIO.

``vision="images"``: each sequence's rendered flight (the one table1's ``--vision images`` runs on, shared through
the stream cache of one ``--out``) through the stereo front end, and of its stream the left camera's observations
only (slamlens.io.left_camera), up to landing: the estimators are monocular, as P2's, and start by static
initialization on the stand-still before take-off, which a monocular VIO needs (no stereo odometry to start in
motion).
"""

from dataclasses import replace
from pathlib import Path

from slamlens.experiments.estimators import peer, preset
from slamlens.experiments.execution import Session, run_ok
from slamlens.experiments.metrics import count_text, mean_or_none, run_ate
from slamlens.experiments.report import REPORT_NOTE, made_by, row_report, size_notes
from slamlens.experiments.sequences import euroc_sequences, flight_window, select
from slamlens.experiments.streams import left_camera_spec, rendered_flight_spec, replay_spec
from slamlens.io.states import read_groundtruth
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
# A rendered flight begins with 2.5 s on the floor (streams.REST_LEAD_S, 50 frames at 20 Hz) in which a monocular
# window has no parallax, so no usable landmark: the engine's rule for lost tracking (50 frames) failed all three
# slamlens rows at frame 51 of V1_02. On images they allow 5 s; GTSAM's smoother has no such rule.
IMAGES_OVERRIDES = ("max_frames_without_landmarks=100",)
ALIGN = "posyaw"
VISIONS = ("simulated", "images")  # Options.vision

# Full: each sequence's flight (sequences.flight_window): a monocular VIO sees no parallax while the MAV stands
# on the floor (EuRoC's first 3-45 s and after landing), so from t = 0 most runs fail there (no usable landmark
# for 51 frames; GTSAM's indeterminate linear system): results/table3/table3_from_t0.md.
FULL = {"runs": 3, "start": "flight", "duration": None, "landmarks": 100, "sequences": []}
# Quick: 4 s while the MAV flies (see table1.QUICK), on one Vicon and one Machine Hall sequence.
QUICK = {"runs": 1, "start": 15.0, "duration": 4.0, "landmarks": 30, "sequences": ["V1_02", "MH_01"]}
# On rendered images the cost is the rendering (~10 CPU-min per whole flight with the front end and the rows):
# one run per sequence, whole flights; quick: 4 s of flight after take-off of one sequence.
IMAGES_FULL = {"runs": 1, "duration": None, "sequences": ["MH_01", "MH_05", "V1_02", "V2_02"]}
IMAGES_QUICK = {"runs": 1, "duration": 4.0, "sequences": ["V1_02"]}


def _estimators(images):
    """The rows, with IMAGES_OVERRIDES for the slamlens presets on rendered images."""
    if not images:
        return ESTIMATORS
    return [replace(e, settings={"overrides": [*e.settings["overrides"], *IMAGES_OVERRIDES]})
            if "overrides" in e.settings else e for e in ESTIMATORS]  # fmt: skip


def _table(out, estimators, sequences, runs, records):
    """A row per estimator, a column of mean ATE per sequence (P2's layout), the count of successful runs, and
    per sequence the link to the ``slamlens report`` page of its runs (one page per sequence: a page draws one
    ground truth)."""
    header = ["estimator", "successful runs", *[s.short for s in sequences], "report"]
    rows = []
    per_estimator = len(sequences) * runs
    for k, entry in enumerate(estimators):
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


def _landing(sequence):
    """(seconds after the first ground-truth pose, absolute ns) of the end of a sequence's flight."""
    start, flight = flight_window(sequence.groundtruth)
    return start + flight, int(read_groundtruth(sequence.groundtruth).t_ns[0]) + round((start + flight) * 1e9)


def _simulated_inputs(session, sequences, sizes):
    """Stream specs and folders of the feature replays, ``runs`` seeds per sequence."""
    specs = [replay_spec(s.groundtruth, seed, **_replay_window(s, sizes)) for s in sequences
             for seed in range(sizes["runs"])]  # fmt: skip
    flights = ", ".join(f"{s.short} {_window_text(spec.settings['config'])}"
                        for s, spec in zip(sequences, specs[::sizes["runs"]]))  # fmt: skip
    notes = [f"replayed window (start + duration after the first ground-truth pose): {flights}"
             + (" -- each sequence's flight, between the stand-stills on the floor (a monocular VIO sees no "
                "parallax there)" if sizes["start"] == "flight" else ""),
             "replayed EuRoC trajectories (simulated mono observations, synthetic IMU); P2 ran on the real images"]
    return specs, session.streams(specs), notes


def _image_inputs(session, sequences, sizes, tracker):
    """Stream specs and folders of the left-camera copies of the rendered flights through ``tracker``, each
    ending at its sequence's landing, ``runs`` seeds (renderings) per sequence."""
    pairs = [(s, rendered_flight_spec(s, seed, tracker, sizes["duration"])) for s in sequences
             for seed in range(sizes["runs"])]  # fmt: skip
    stereo = session.streams([spec for _, spec in pairs])
    specs = [left_camera_spec(d, spec.seed, _landing(s)[1]) for (s, spec), d in zip(pairs, stereo)]
    windows = []
    for s, spec in pairs[::sizes["runs"]]:
        config = spec.settings["config"]
        end = min(_landing(s)[0], config["start"] + config.get("duration", float("inf")))
        windows.append(f"{s.short} {config['start']:.1f} s + {end - config['start']:.1f} s")
    notes = [f"rendered window (start + duration after the first ground-truth pose): {', '.join(windows)} -- from "
             "2.5 s before take-off (static initialization on the floor: a monocular VIO cannot start in motion "
             "without stereo odometry) to " + ("landing" if sizes["duration"] is None else
                                              f"{sizes['duration']:g} s after take-off"),
             "RENDERED images (slamlens simulate euroc-replay --render: textured room, EuRoC's calibration, "
             f"synthetic ADIS16448 IMU) along the real trajectories through the stereo {tracker} front end, of whose "
             "stream the estimators see the LEFT camera only (monocular, as P2): its landmarks were born from stereo "
             "matches and its tracks pass the stereo front end's checks, which a monocular front end would not have; "
             "not EuRoC's real images, which P2 ran on",
             f"{sizes['runs']} run (rendering) per sequence and estimator, not P2's 3: rendering costs ~55 ms CPU per "
             "stereo frame, ~10 CPU-min per whole flight through the front end and the four rows"]
    return specs, session.streams(specs), notes


def reproduce(options):
    """Run P2 Table 3; returns the paths written."""
    images = options.vision == "images"
    sizes = options.sizes(IMAGES_FULL, IMAGES_QUICK) if images else options.sizes(FULL, QUICK)
    runs = sizes["runs"]
    sequences = select(euroc_sequences(), sizes["sequences"])
    with Session(options) as session:
        if images:
            stream_specs, dirs, input_notes = _image_inputs(session, sequences, sizes, options.tracker)
        else:
            stream_specs, dirs, input_notes = _simulated_inputs(session, sequences, sizes)
        estimators = _estimators(images)
        records = session.runs([e.spec(d, s.seed) for e in estimators for d, s in zip(dirs, stream_specs)])
    ours = _table(Path(options.out), estimators, sequences, runs, records)
    published = read_published("p2_table3_ate")
    available = {s.short for s in euroc_sequences()}
    missing = [c for c in published.header[1:] if c not in available]
    not_run = [c for c in published.header[1:] if c in available and c not in ours.header]
    landmarks = {} if images else {"landmarks_per_frame": sizes["landmarks"]}
    ours.notes = size_notes(options, runs=runs, duration_s=sizes["duration"] or "full", **landmarks) + [
        input_notes[0],
        f"mean ATE RMS [m] over the successful runs after {ALIGN} alignment; '-' = no successful run",
        REPORT_NOTE + ", one page per sequence",
        *input_notes[1:],
        "every row uses smart factors, as in P2: GTSAM's IncrementalFixedLagSmoother with smart projection "
        f"factors (Inc. FLS; a landmark's factor enters after {PEER_MIN_TRACK_LENGTH} frames: shorter mono tracks "
        "made GTSAM's Cholesky fail), the engine's landmarks=smart for the slamlens rows",
    ] + ([f"slamlens rows on images: {' '.join(IMAGES_OVERRIDES)} (the stand-still before take-off gives a "
          "monocular window no usable landmark for 50 frames)"] if images else []) + (
        [f"paper sequences without a ground truth in the shared data: {', '.join(missing)}"] if missing else []) + (
        [f"paper sequences not run here: {', '.join(not_run)}"] if not_run else [])
    table = with_published(ours, published, ["estimator"])
    inputs = f"rendered images, {options.tracker} front end, left camera" if images else "replayed EuRoC"
    title = f"P2 Table 3: mean ATE RMS [m] over {runs} run{'s' if runs > 1 else ''} on {inputs}" + (
        " (QUICK)" if options.quick else "")
    seeds = [s.seed for s in stream_specs]
    return list(write_table(Path(options.out), "table3", title, table, made_by(options, seeds, records)))
