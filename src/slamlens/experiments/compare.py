"""``slamlens compare``: every design choice on one set of streams -- accuracy, consistency and cost in one table.

A comparison crosses presets x charts x FEJ (plus the GTSAM peers) on scenes; each scene is N streams (the
seeds 0..N-1), simulated once and cached like ``reproduce``'s, and every combination runs on the same N streams.
The axes are settings of the presets, written out in CHART_SETTINGS and FEJ_SETTINGS:

- chart ``traditional``: chart=traditional_global with exact IMU Jacobians; ``right_invariant``: P2's
  right-invariant chart with its eq. 25 identity IMU Jacobians (with exact ones J N = O(residual): RI-FLS exact
  is far outside the NEES band in results/table2).
- FEJ ``off``: fej=false with the world-frame IMU error of the chart; ``on``: first-estimate Jacobians with
  Forster's body-frame IMU error (the fej-fls recipe, OpenVINS' FEJ: the body error is invariant, so J N = 0 at
  the mixed points FEJ evaluates; tests/test_vio_nullspace.py).

A combination is the preset with those settings replaced; two combinations that resolve to the same settings
(fls with the right-invariant chart is ri-fls) run once, and the table says which preset a row is. A
combination the engine refuses (validated against the scene's calibration, e.g. ekf on a mono camera) is a
row with the validation's message, never dropped.

Per scene x combination: runs ok/total (status ok and final position error <= 100 m), ATE (posyaw-aligned
translation RMSE) mean and std over the ok runs, NEES of position / orientation / pose over the last 10 s
(P2 eq. 26, averaged over the runs) with the 95 % chi-square band of the run count and whether all three lie
inside it, and CPU milliseconds per frame (median and 90th percentile over the frames of the ok runs).
"""

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from slamlens.eval import monte_carlo_from_dirs
from slamlens.io.run_output import read_run_output
from slamlens.estimator_names import is_peer
from slamlens.experiments.estimators import Entry
from slamlens.experiments.execution import Session, run_ok
from slamlens.experiments.figures import plot_nees_histories, plot_pareto
from slamlens.experiments.metrics import count_text, run_ate
from slamlens.experiments.report import REPORT_NOTE, made_by, row_report, size_notes
from slamlens.experiments.sequences import euroc_sequences, flight_window, select
from slamlens.experiments.streams import replay_spec, torus_spec
from slamlens.experiments.tables import Table, write_table

CHART_SETTINGS = {
    "traditional": ("chart=traditional_global", "imu_jacobians=exact"),
    "right_invariant": ("chart=right_invariant", "imu_jacobians=identity", "prior_jacobian=fixed"),
}
FEJ_SETTINGS = {
    "off": ("fej=false", "imu_error=world"),
    "on": ("fej=true", "imu_error=body"),
}
ALL_PRESETS = ("ekf", "iekf", "msckf", "imsckf", "swf", "okvis", "fls", "ri-fls", "fej-fls", "batch")
# batch re-solves the whole run every frame, so a run costs the square of its length (a 30 s stereo replay:
# 80 ms per frame against fls' 5): by default it runs on the first BATCH_RUNS streams of a scene, which its rows say.
BATCH_RUNS = 5
PEERS = ("gtsam-inc-fls", "gtsam-batch-fls", "gtsam-isam2")
PEER_COVARIANCE_EVERY = 5  # as results/table2: the 15x15 marginal at every 5th frame and the last
SCENE_KINDS = ("torus", "torus-stereo", "replay:SEQUENCE_OR_FILE", "stream:DIR")
MAX_FINAL_POSITION_ERROR_M = 100.0
LAST_SECONDS = 10.0
ALIGN = "posyaw"
DEFAULT_STEREO_BASELINE_M = 0.11  # EuRoC's rig

FULL = {"runs": 25, "duration": 60.0, "landmarks": 40}
QUICK = {"runs": 2, "duration": 5.0, "landmarks": 25}


@dataclass(frozen=True)
class Scene:
    """Where a comparison runs: a name for the table and the stream specs to simulate (or given stream folders)."""

    name: str
    stream_specs: tuple = ()  # RunSpecs of experiments.streams (simulated, cached)
    stream_dirs: tuple = ()  # existing stream folders (stream:DIR)
    note: str = ""


@dataclass(frozen=True)
class Combination:
    """One row: a preset with a chart and FEJ choice, or a GTSAM peer."""

    estimator: str
    chart: str = ""  # "" for a peer
    fej: str = ""
    overrides: tuple = ()
    same_as: tuple = field(default=(), compare=False)  # presets whose own settings these are
    max_runs: int | None = None  # run on the first max_runs streams of a scene only

    @property
    def is_peer(self):
        return is_peer(self.estimator)

    @property
    def label(self):
        if self.is_peer:
            return self.estimator
        return f"{self.estimator} {self.chart} fej={self.fej}"

    def entry(self):
        if self.is_peer:
            return Entry(self.label, self.estimator, {"covariance_every": PEER_COVARIANCE_EVERY})
        return Entry(self.label, self.estimator, {"overrides": list(self.overrides)}, max_runs=self.max_runs)


def _split_list(text, what, allowed=None):
    items = [s.strip() for s in str(text).split(",") if s.strip()]
    if not items:
        raise ValueError(f"--{what}: expected a comma-separated list, got '{text}'")
    if allowed is not None:
        unknown = [s for s in items if s not in allowed]
        if unknown:
            raise ValueError(f"--{what}: unknown value '{unknown[0]}': expected one of {', '.join(allowed)}")
    return items


def parse_presets(text):
    from slamlens.estimators.presets import PRESETS

    if text == "all":
        return list(ALL_PRESETS)
    return _split_list(text, "presets", list(PRESETS))


def parse_axes(charts, fej):
    return _split_list(charts, "charts", list(CHART_SETTINGS)), _split_list(fej, "fej", list(FEJ_SETTINGS))


def parse_peers(text):
    return [] if not text or text == "none" else _split_list(text, "peers", list(PEERS))


def parse_scenes(text, sizes, stereo_baseline=DEFAULT_STEREO_BASELINE_M, data_dir=None):
    """Scenes of ``--scenes``: torus (P2's, mono), torus-stereo, replay:GT (a EuRoC sequence name or prefix, or a
    ground-truth file, replayed stereo over its flight), stream:DIR (an existing stream folder, one run)."""
    scenes = []
    runs, duration, landmarks = sizes["runs"], float(sizes["duration"]), sizes["landmarks"]
    for item in _split_list(text, "scenes"):
        kind, _, arg = item.partition(":")
        if kind in ("torus", "torus-stereo") and not arg:
            baseline = stereo_baseline if kind == "torus-stereo" else 0.0
            specs = tuple(torus_spec(seed, duration=duration, target_per_frame=landmarks, stereo_baseline=baseline)
                          for seed in range(runs))  # fmt: skip
            what = "mono" if kind == "torus" else f"stereo, baseline {baseline:g} m"
            scenes.append(Scene(kind, specs, note=f"{kind}: P2's torus, {what}, {duration:g} s, "
                                                  f"{landmarks} landmarks per frame"))  # fmt: skip
        elif kind == "replay" and arg:
            scenes.append(_replay_scene(arg, runs, duration, landmarks, data_dir))
        elif kind == "stream" and arg:
            folder = Path(arg)
            if not (folder / "stream.json").exists() and not folder.is_dir():
                raise ValueError(f"--scenes: stream folder '{arg}' does not exist")
            scenes.append(Scene(f"stream:{folder.name}", stream_dirs=(folder.resolve(),),
                                note=f"stream:{folder.name}: the stream folder {folder}, one run"))  # fmt: skip
        else:
            raise ValueError(f"--scenes: unknown scene '{item}': expected {', '.join(SCENE_KINDS)}")
    names = [s.name for s in scenes]
    if len(set(names)) != len(names):
        raise ValueError(f"--scenes: a scene is given twice ({', '.join(names)})")
    return scenes


def _replay_scene(arg, runs, duration, landmarks, data_dir):
    path = Path(arg)
    if path.is_file():
        groundtruth, name = path, path.stem
    else:
        sequence = select(euroc_sequences(data_dir), [arg])[0]
        groundtruth, name = sequence.groundtruth, sequence.short
    start, flight = flight_window(groundtruth)
    length = min(duration, flight)
    specs = tuple(replay_spec(groundtruth, seed, start=round(start, 3), duration=round(length, 3),
                              target_per_frame=landmarks) for seed in range(runs))  # fmt: skip
    return Scene(f"replay:{name}", specs, note=f"replay:{name}: {groundtruth.name} replayed stereo with the "
                                              f"synthetic IMU from {start:.1f} s (take-off) for {length:g} s, "
                                              f"{landmarks} landmarks per frame")  # fmt: skip


def combinations(presets, charts, fejs, peers, batch_runs=BATCH_RUNS):
    """Every preset x chart x FEJ (identical settings merged into the first) and the peers, in order; batch
    combinations run on the first ``batch_runs`` streams of a scene."""
    from slamlens.estimators.presets import PRESETS, preset_settings, resolve

    out, seen = [], {}
    named = {p: preset_settings(p) for p in PRESETS}
    for name in presets:
        for chart in charts:
            for fej in fejs:
                overrides = CHART_SETTINGS[chart] + FEJ_SETTINGS[fej]
                settings = resolve(name, overrides)
                if settings in seen:
                    continue
                same = tuple(p for p, s in named.items() if s == settings)
                seen[settings] = len(out)
                max_runs = batch_runs if settings.batch else None
                out.append(Combination(name, chart, fej, overrides, same, max_runs))
    return out + [Combination(p) for p in peers]


def refusal(combination, calibration):
    """The engine's validation message when it refuses ``combination`` on a stream with ``calibration``, else
    None (peers: None)."""
    if combination.is_peer:
        return None
    from slamlens.estimators.presets import resolve
    from slamlens.estimators.runner import engine_settings

    try:
        engine_settings(resolve(combination.estimator, combination.overrides), calibration)
    except ValueError as exc:
        return str(exc)
    return None


def _cpu_per_frame(run_dir):
    timing = read_run_output(run_dir).timing or {}
    return timing.get("per_frame_cpu_seconds") or []


@dataclass
class Cell:
    """The numbers of one scene x combination."""

    ok: int = 0
    total: int = 0
    ate: list = field(default_factory=list)
    mc: object = None
    cpu_ms: np.ndarray = field(default_factory=lambda: np.zeros(0))
    note: str = ""

    def nees(self, component):
        return None if self.mc is None else self.mc.summary(LAST_SECONDS)[f"nees_{component}"]

    def inside(self):
        """Which NEES components lie outside the 95 % band ([] = consistent), None without NEES."""
        if self.mc is None:
            return None
        s = self.mc.summary(LAST_SECONDS)
        outside = []
        for c in ("position", "orientation", "pose"):
            low, high = s[f"nees_{c}_band95"]
            if s[f"nees_{c}"] > high:
                outside.append(f"{c} high")
            elif s[f"nees_{c}"] < low:
                outside.append(f"{c} low")
        return outside

    @property
    def consistent(self):
        return self.inside() == []


def summarize(records):
    """Cell of one combination's RunRecords on one scene."""
    cell = Cell(total=len(records))
    finished = [r for r in records if r.status != "error"]
    if not finished:
        cell.note = "every run crashed" if records else ""
        return cell
    try:
        cell.mc = monte_carlo_from_dirs([r.run_dir for r in finished],
                                        max_final_position_error=MAX_FINAL_POSITION_ERROR_M)  # fmt: skip
    except ValueError as exc:  # no successful run, or a covariance that is not positive definite
        cell.note = str(exc)
    excluded = {str(d) for d, _ in cell.mc.excluded} if cell.mc is not None else set()
    good = [r for r in finished if run_ok(r) and str(r.run_dir) not in excluded and cell.mc is not None]
    cell.ok = len(good)
    cell.ate = [run_ate(r.run_dir, ALIGN).translation_rmse_m for r in good]
    cell.cpu_ms = 1e3 * np.concatenate([np.asarray(_cpu_per_frame(r.run_dir), float) for r in good] or [[]])
    failures = [(r.result or {}).get("message", "") for r in finished if not run_ok(r)]
    if failures and not cell.note:
        cell.note = f"{len(failures)} failed, e.g.: {failures[0]}"
    return cell


COLUMNS = ["scene", "estimator", "chart", "fej", "preset", "runs ok", "ATE mean [m]", "ATE std [m]",
           "NEES position", "NEES orientation", "NEES pose", "band position/orientation", "band pose",
           "consistent", "CPU ms/frame median", "CPU ms/frame p90", "report", "note"]  # fmt: skip


def _band_text(cell, component):
    if cell.mc is None:
        return None
    low, high = cell.mc.band[component]
    return f"[{low:.2f}, {high:.2f}]"


def row(scene, combination, cell, skipped=None, report=None):
    estimator = combination.estimator
    chart = combination.chart or "-"
    fej = combination.fej or "-"
    same = ", ".join(combination.same_as) or None
    if skipped is not None:
        return [scene, estimator, chart, fej, same, "skipped", *[None] * 11, f"skipped: {skipped}"]
    outside = cell.inside()
    consistent = None if outside is None else ("in" if not outside else "out: " + ", ".join(outside))
    ate = np.asarray(cell.ate)
    cpu = cell.cpu_ms
    return [scene, estimator, chart, fej, same, count_text(cell.ok, cell.total),
            float(ate.mean()) if ate.size else None, float(ate.std(ddof=1)) if ate.size > 1 else None,
            cell.nees("position"), cell.nees("orientation"), cell.nees("pose"),
            _band_text(cell, "position"), _band_text(cell, "pose"), consistent,
            float(np.median(cpu)) if cpu.size else None, float(np.percentile(cpu, 90)) if cpu.size else None,
            report, cell.note or None]  # fmt: skip


def _scene_figures(out, scene, cells, quick):
    suffix = " (QUICK)" if quick else ""
    stem = scene.name.replace(":", "_")
    points = [(c.label, float(np.mean(cell.ate)), float(np.median(cell.cpu_ms)), cell.consistent)
              for c, cell in cells if cell.ate and cell.cpu_ms.size]  # fmt: skip
    written = []
    if points:
        written.append(plot_pareto(points, out / f"pareto_{stem}.png",
                                   f"{scene.name}: ATE against CPU per frame{suffix}"))  # fmt: skip
    histories = {c.label: cell.mc for c, cell in cells if cell.mc is not None}
    if histories:
        for component in ("position", "orientation"):
            written.append(plot_nees_histories(histories, out / f"nees_{component}_{stem}.png",
                                               f"{scene.name}: {component} NEES over runs{suffix}", component))
    return written


def compare(options, scenes, combos):
    """Run every combination on every scene's streams; write compare.md/.csv and the figures; returns the paths."""
    from slamlens.io.stream import Stream

    out = Path(options.out)
    rows, seeds, all_records, written = [], [], [], []
    notes = [s.note for s in scenes]
    with Session(options) as session:
        for scene in scenes:
            dirs = list(scene.stream_dirs) + (session.streams(list(scene.stream_specs)) if scene.stream_specs else [])
            stream_seeds = [s.seed for s in scene.stream_specs] or [0] * len(dirs)
            seeds += stream_seeds
            calibration = Stream.open(dirs[0]).calibration
            runnable = [(c, refusal(c, calibration), c.entry().runs(len(dirs))) for c in combos]
            specs = [c.entry().spec(d, seed) for c, why, count in runnable if why is None
                     for d, seed in list(zip(dirs, stream_seeds))[:count]]  # fmt: skip
            records = session.runs(specs)
            all_records += records
            cells, k = [], 0
            for c, why, count in runnable:
                if why is not None:
                    rows.append(row(scene.name, c, None, skipped=why))
                    continue
                cell_records = records[k:k + count]
                k += count
                cell = summarize(cell_records)
                if count < len(dirs):
                    fewer = f"on the first {count} of the {len(dirs)} streams (--batch-runs)"
                    cell.note = f"{fewer}; {cell.note}" if cell.note else fewer
                cells.append((c, cell))
                report = row_report(out, f"{scene.name} {c.label}", f"slamlens compare: {c.label} on {scene.name}",
                                    cell_records)  # fmt: skip
                rows.append(row(scene.name, c, cell, report=report))
            written += _scene_figures(out, scene, cells, options.quick)
    runs = max((len(s.stream_specs) or len(s.stream_dirs)) for s in scenes)
    table = Table(COLUMNS, rows, size_notes(options, runs_per_scene=runs) + notes + [
        "chart traditional = " + " ".join(CHART_SETTINGS["traditional"]) + "; right_invariant = "
        + " ".join(CHART_SETTINGS["right_invariant"]) + " (P2 eq. 25)",
        "fej off = " + " ".join(FEJ_SETTINGS["off"]) + "; on = " + " ".join(FEJ_SETTINGS["on"])
        + " (first-estimate Jacobians with Forster's body-frame IMU error)",
        "preset: the presets whose own settings the row is (a P1/P2 default); identical combinations run once",
        f"runs ok: status ok and final position error <= {MAX_FINAL_POSITION_ERROR_M:g} m; ATE: translation RMSE "
        f"after {ALIGN} alignment, mean and std over the ok runs",
        f"NEES (P2 eq. 26) averaged over the runs and the last {LAST_SECONDS:g} s (expected 3, 3, 6); band: the "
        "two-sided 95 % chi-square band of the run-averaged NEES for the ok run count; consistent: all three inside",
        "CPU ms/frame: process CPU time of each frame (time.process_time; the peers: adapter + update + estimate, "
        "covariance queries excluded), median and 90th percentile over the frames of the ok runs",
        f"peers: GTSAM's smoothers fed the same streams, covariance at every {PEER_COVARIANCE_EVERY}th frame",
        REPORT_NOTE,
    ])  # fmt: skip
    title = "slamlens compare: accuracy, consistency and cost on the same streams" + (
        " (QUICK)" if options.quick else "")  # fmt: skip
    written = list(write_table(out, "compare", title, table, made_by(options, seeds, all_records))) + written
    return written


__all__ = ["ALL_PRESETS", "CHART_SETTINGS", "FEJ_SETTINGS", "FULL", "PEERS", "QUICK", "Combination", "Scene",
           "combinations", "compare", "parse_axes", "parse_peers", "parse_presets", "parse_scenes",
           "refusal"]  # fmt: skip
