"""The run-output folder that ``slamlens run``, the estimators and the GTSAM peers all write, and its reader.

A run directory holds (written as a transaction, ``slamlens.io.run_folder``: one writer at a time, built in a
hidden sibling folder that replaces the run directory only when complete, so a reader sees the previous run or
this one, never a mix):

- ``trajectory.txt``        TUM poses T_WB (seconds on the input clock; for evo and ``slamlens evaluate``);
- ``states.csv``            ``t_ns, p(3), q(w,x,y,z), v(3), b_g(3), b_a(3)`` per frame (slamlens.io.states);
- ``covariance.npz``        optional: ``covariance`` (N, 15, 15) per frame in the error order
                            (dtheta, dv, dp, db_g, db_a) of the chart named by run.json ``covariance_chart``,
                            and ``t`` (N,) int64 nanoseconds on the states' clock;
- ``health.csv``            optional: the estimator's per-frame self-assessment (``slamlens.estimators.health``):
                            ``frame, t, chi2, dof, used, rejected, undetermined, refused, low_parallax, imu_gap_s,
                            position_sigma_m, flags`` (flags: the reasons the frame was flagged, ``;``-separated, empty if none);
- ``timing.json``           a JSON object of timings, e.g. ``{"frames": N, "total_seconds": s,
                            "per_frame_seconds": [...]}`` (free keys; numbers must be finite);
- ``groundtruth_states.csv``, ``groundtruth.txt`` or ``groundtruth_positions.csv``: optional ground truth (full
  states, TUM poses, or ``#t_ns,px,py,pz`` positions only);
- ``run.json``              ``format``, ``estimator``, ``settings``, ``input``, ``seed``, ``t0_ns`` (stream start),
                            ``covariance_chart``, ``groundtruth`` (file name or null), ``status`` ("ok",
                            "degraded", "failed" or "interrupted"), ``message``, ``health`` (the estimator's
                            own consistency verdict, ``slamlens.estimators.health``; absent for the peers), ``slamlens_version``, ``slamlens_git`` (the commit, or null
                            when not run from a git checkout).
"""

import json
import math
import shutil
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from slamlens.io.atomic import atomic_write
from slamlens.io.errors import InputFileError
from slamlens.io.run_folder import RunFolderTransaction
from slamlens.io.states import NavStates, read_position_csv, read_states_csv, write_position_csv, write_states_csv
from slamlens.io.text import read_input_text
from slamlens.io.tum import Trajectory, read_tum, write_tum
from slamlens.manifold import CHART_KINDS
from slamlens.version import __version__, git_commit

RUN_FORMAT = "slamlens-run/1"
TRAJECTORY_FILE = "trajectory.txt"
STATES_FILE = "states.csv"
COVARIANCE_FILE = "covariance.npz"
TIMING_FILE = "timing.json"
INFO_FILE = "run.json"
GROUNDTRUTH_STATES_FILE = "groundtruth_states.csv"
GROUNDTRUTH_TUM_FILE = "groundtruth.txt"
GROUNDTRUTH_POSITIONS_FILE = "groundtruth_positions.csv"
HEALTH_FILE = "health.csv"
STATUSES = ("ok", "degraded", "failed", "interrupted")
COMPLETED = ("ok", "degraded")  # the statuses of a run that reached the end of its input
OPTIONAL_FILES = (STATES_FILE, TRAJECTORY_FILE, COVARIANCE_FILE, GROUNDTRUTH_STATES_FILE, GROUNDTRUTH_TUM_FILE,
                  GROUNDTRUTH_POSITIONS_FILE, HEALTH_FILE)
# Written into a finished run folder by `slamlens run --record-landmarks / --format`: they describe that run
# only, so a new run does not carry them over from the folder it replaces.
DERIVED_FILES = ("landmarks.csv", "trajectory_euroc.csv", "trajectory_kitti.txt")
RUN_FILES = (*OPTIONAL_FILES, TIMING_FILE, INFO_FILE, *DERIVED_FILES)


@dataclass
class CovarianceSeries:
    """Per-frame 15x15 covariances of the error (dtheta, dv, dp, db_g, db_a) in the chart ``chart``."""

    t_ns: np.ndarray  # (N,) int64
    covariance: np.ndarray  # (N, 15, 15)
    chart: str = "traditional_global"

    @property
    def t(self):
        return self.t_ns.astype(np.float64) * 1e-9

    def validate(self, where="covariance"):
        n = self.t_ns.size
        if self.covariance.shape != (n, 15, 15):
            raise ValueError(f"{where}: 'covariance' has shape {self.covariance.shape}, expected ({n}, 15, 15)")
        if self.chart not in CHART_KINDS:
            raise ValueError(f"{where}: chart '{self.chart}' is not one of {', '.join(CHART_KINDS)}")
        bad = ~np.all(np.isfinite(self.covariance), axis=(1, 2))
        if np.any(bad):
            raise ValueError(f"{where}: frame {int(np.argmax(bad))} holds NaN or infinite values")
        asym = np.abs(self.covariance - self.covariance.transpose(0, 2, 1)).max(axis=(1, 2))
        scale = np.abs(self.covariance).max(axis=(1, 2)) + 1e-300
        if np.any(asym > 1e-8 * scale):
            raise ValueError(f"{where}: frame {int(np.argmax(asym > 1e-8 * scale))} is not symmetric")
        diag_bad = np.any(np.diagonal(self.covariance, axis1=1, axis2=2) <= 0, axis=1)
        if np.any(diag_bad):
            raise ValueError(f"{where}: frame {int(np.argmax(diag_bad))} has a non-positive variance")
        if n and np.any(np.diff(self.t_ns) <= 0):
            raise ValueError(f"{where}: timestamps do not increase")


@dataclass
class RunInfo:
    """What ``run.json`` records about a run."""

    estimator: str
    settings: dict = field(default_factory=dict)
    input: str = ""
    seed: int | None = None
    t0_ns: int = 0
    status: str = "ok"
    message: str = ""
    health: dict | None = None
    input_notes: dict = field(default_factory=dict)  # e.g. the front end's low_feature_stretches

    def to_dict(self, covariance_chart, groundtruth_file):
        extra = {} if self.health is None else {"health": self.health}
        return {
            "format": RUN_FORMAT,
            "estimator": self.estimator,
            "settings": self.settings,
            "input": self.input,
            "seed": self.seed,
            "t0_ns": int(self.t0_ns),
            "covariance_chart": covariance_chart,
            "groundtruth": groundtruth_file,
            "status": self.status,
            "message": self.message,
            **({"input_notes": self.input_notes} if self.input_notes else {}),
            "slamlens_version": __version__,
            "slamlens_git": git_commit(),
            **extra,
        }


@dataclass
class RunOutput:
    """A run as read back: ``info`` is the run.json dict; absent optional parts are None."""

    directory: Path
    info: dict
    trajectory: Trajectory | None
    states: NavStates | None
    covariance: CovarianceSeries | None
    timing: dict
    groundtruth: NavStates | Trajectory | None


def _check_finite_json(value, where):
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"{where}: NaN or infinite value")
    if isinstance(value, dict):
        for k, v in value.items():
            _check_finite_json(v, f"{where}.{k}")
    if isinstance(value, (list, tuple)):
        for k, v in enumerate(value):
            _check_finite_json(v, f"{where}[{k}]")


def _write_json(path, data):
    _check_finite_json(data, str(path))
    with atomic_write(path) as f:
        json.dump(data, f, indent=2, allow_nan=False, default=_json_default)
        f.write("\n")


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not JSON serializable")


def check_run_status(info, has_states):
    """ValueError unless ``info.status`` is a run status, and a completed run has states."""
    if info.status not in STATUSES:
        raise ValueError(f"run status '{info.status}' is not one of {', '.join(STATUSES)}")
    if not has_states and info.status in COMPLETED:
        raise ValueError("a successful run must have states")


def write_run_output(run_dir, info, states=None, covariance=None, timing=None, groundtruth=None):
    """Write a run folder (see module docstring). ``states`` may be None only for a run that did not complete.

    ``info`` is a RunInfo; ``covariance`` a CovarianceSeries; ``timing`` a dict; ``groundtruth`` NavStates
    (e.g. a stream's ``groundtruth_states``; written as groundtruth_states.csv when velocity and biases are
    known, else as groundtruth.txt) or a Trajectory (written as groundtruth.txt). The folder replaces an earlier
    run in ``run_dir`` only once complete (files of it that are not run files are kept).
    """
    check_run_status(info, states is not None)
    with RunFolderTransaction(run_dir, RUN_FILES) as tx:
        if states is not None:
            write_states_csv(tx.path / STATES_FILE, states)
            header = f"{info.estimator} timestamp tx ty tz qx qy qz qw"
            write_tum(tx.path / TRAJECTORY_FILE, states.trajectory(), header=header)
        if covariance is not None:
            covariance.validate(str(Path(run_dir) / COVARIANCE_FILE))
            with atomic_write(tx.path / COVARIANCE_FILE, "wb") as f:
                np.savez(f, covariance=covariance.covariance, t=covariance.t_ns.astype(np.int64))
        chart = covariance.chart if covariance is not None else None
        finish_run_folder(tx.path, info, chart, timing, groundtruth)
        tx.commit()


def finish_run_folder(folder, info, covariance_chart, timing, groundtruth):
    """The end of every run folder write into ``folder`` (a transaction's partial folder): timing.json, the ground
    truth, and ``run.json`` last.

    ``groundtruth`` as in :func:`write_run_output`, or a path to a states CSV slamlens wrote (e.g. a stream's
    ``groundtruth_states.csv``), copied byte for byte without parsing it, so a long stream's ground truth is
    never held in memory."""
    folder = Path(folder)
    _write_json(folder / TIMING_FILE, dict(timing or {}))
    groundtruth_file = None
    if isinstance(groundtruth, (str, Path)):
        groundtruth_file = GROUNDTRUTH_STATES_FILE
        with open(groundtruth, "rb") as src, atomic_write(folder / groundtruth_file, "wb") as dst:
            shutil.copyfileobj(src, dst, 1 << 20)
    elif isinstance(groundtruth, (NavStates, Trajectory)) and not groundtruth.has_orientation:
        groundtruth_file = GROUNDTRUTH_POSITIONS_FILE
        write_position_csv(folder / groundtruth_file, groundtruth)
    elif isinstance(groundtruth, NavStates) and groundtruth.is_full:
        groundtruth_file = GROUNDTRUTH_STATES_FILE
        write_states_csv(folder / groundtruth_file, groundtruth)
    elif isinstance(groundtruth, (NavStates, Trajectory)):
        groundtruth_file = GROUNDTRUTH_TUM_FILE
        poses = groundtruth.trajectory() if isinstance(groundtruth, NavStates) else groundtruth
        write_tum(folder / groundtruth_file, poses, header="ground truth timestamp tx ty tz qx qy qz qw")
    elif groundtruth is not None:
        raise TypeError(f"groundtruth must be NavStates, a Trajectory or a path, got {type(groundtruth).__name__}")
    _write_json(folder / INFO_FILE, info.to_dict(covariance_chart, groundtruth_file))


def read_json_object(path):
    """A JSON file holding an object; InputFileError with the line of a syntax error."""
    path = Path(path)
    text = read_input_text(path)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputFileError(path, f"invalid JSON: {exc.msg}", line=exc.lineno) from exc
    if not isinstance(data, dict):
        raise InputFileError(path, "expected a JSON object at the top level")
    return data


def _read_info(run_dir):
    path = run_dir / INFO_FILE
    if not path.is_file():
        raise InputFileError(run_dir, f"not a complete run folder: '{INFO_FILE}' is missing")
    info = read_json_object(path)
    if info.get("format") != RUN_FORMAT:
        raise InputFileError(path, f"field 'format' is {info.get('format')!r}, expected '{RUN_FORMAT}'")
    for key in ("estimator", "status", "t0_ns"):
        if key not in info:
            raise InputFileError(path, f"missing field '{key}'")
    if info["status"] not in STATUSES:
        raise InputFileError(path, f"field 'status' is {info['status']!r}, expected one of {', '.join(STATUSES)}")
    chart = info.get("covariance_chart")
    if chart is not None and chart not in CHART_KINDS:
        raise InputFileError(path, f"field 'covariance_chart' is {chart!r}, expected one of {', '.join(CHART_KINDS)}")
    return info


def read_covariance(path, chart):
    """Read ``covariance.npz`` (keys ``covariance`` (N, 15, 15) and ``t`` int64 ns) as a CovarianceSeries."""
    try:
        with np.load(path, allow_pickle=False) as data:
            missing = {"covariance", "t"} - set(data.files)
            if missing:
                raise InputFileError(path, f"missing array(s) {', '.join(sorted(missing))}")
            t, P = data["t"], data["covariance"]
    except (OSError, ValueError) as exc:
        if isinstance(exc, InputFileError):
            raise
        raise InputFileError(path, f"cannot read as .npz: {exc}") from exc
    if not np.issubdtype(t.dtype, np.integer):
        raise InputFileError(path, f"array 't' must hold int64 nanoseconds, got dtype {t.dtype}")
    series = CovarianceSeries(t_ns=t.astype(np.int64), covariance=P.astype(np.float64), chart=chart)
    try:
        series.validate("")
    except ValueError as exc:
        raise InputFileError(path, str(exc).lstrip(": ")) from exc
    return series


def _read_run_groundtruth(path):
    """A run folder's ground truth: its states CSV (full states), positions CSV (NavStates, positions only) or
    TUM file (poses)."""
    path = Path(path)
    if path.name == GROUNDTRUTH_POSITIONS_FILE:
        return read_position_csv(path)
    return read_states_csv(path) if path.suffix.lower() == ".csv" else read_tum(path)


def read_run_output(run_dir):
    """Read and validate a run folder; InputFileError names the offending file (and line where it applies)."""
    run_dir = Path(run_dir)
    info = _read_info(run_dir)
    states = read_states_csv(run_dir / STATES_FILE) if (run_dir / STATES_FILE).is_file() else None
    if states is None and info["status"] in COMPLETED:
        raise InputFileError(run_dir / STATES_FILE, "missing, but run.json says the run succeeded")
    trajectory = read_tum(run_dir / TRAJECTORY_FILE) if (run_dir / TRAJECTORY_FILE).is_file() else None
    covariance = None
    if (run_dir / COVARIANCE_FILE).is_file():
        if info.get("covariance_chart") is None:
            raise InputFileError(run_dir / INFO_FILE, f"'{COVARIANCE_FILE}' exists but 'covariance_chart' is not set")
        covariance = read_covariance(run_dir / COVARIANCE_FILE, info["covariance_chart"])
    timing = read_json_object(run_dir / TIMING_FILE) if (run_dir / TIMING_FILE).is_file() else {}
    groundtruth = None
    if info.get("groundtruth"):
        gt_path = run_dir / info["groundtruth"]
        if not gt_path.is_file():
            raise InputFileError(run_dir / INFO_FILE, f"field 'groundtruth' names missing file '{info['groundtruth']}'")
        groundtruth = _read_run_groundtruth(gt_path)
    return RunOutput(directory=run_dir, info=info, trajectory=trajectory, states=states, covariance=covariance,
                     timing=timing, groundtruth=groundtruth)  # fmt: skip
