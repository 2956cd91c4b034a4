"""The run-output folder that ``slamlens run``, the estimators and the GTSAM peers all write, and its reader.

A run directory holds (every file written atomically, ``run.json`` last, so a folder with ``run.json`` is
complete):

- ``trajectory.txt``        TUM poses T_WB (seconds on the input clock; for evo and ``slamlens evaluate``);
- ``states.csv``            ``t_ns, p(3), q(w,x,y,z), v(3), b_g(3), b_a(3)`` per frame (slamlens.io.states);
- ``covariance.npz``        optional: ``covariance`` (N, 15, 15) per frame in the error order
                            (dtheta, dv, dp, db_g, db_a) of the chart named by run.json ``covariance_chart``,
                            and ``t`` (N,) int64 nanoseconds on the states' clock;
- ``timing.json``           a JSON object of timings, e.g. ``{"frames": N, "total_seconds": s,
                            "per_frame_seconds": [...]}`` (free keys; numbers must be finite);
- ``groundtruth_states.csv`` or ``groundtruth.txt``: optional ground truth (full states, or TUM poses only);
- ``run.json``              ``format``, ``estimator``, ``settings``, ``input``, ``seed``, ``t0_ns`` (stream start),
                            ``covariance_chart``, ``groundtruth`` (file name or null), ``status`` ("ok" or
                            "failed"), ``message``, ``slamlens_version``, ``slamlens_git`` (the commit, or null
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
from slamlens.io.states import NavStates, read_states_csv, write_states_csv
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
STATUSES = ("ok", "failed")
OPTIONAL_FILES = (STATES_FILE, TRAJECTORY_FILE, COVARIANCE_FILE, GROUNDTRUTH_STATES_FILE, GROUNDTRUTH_TUM_FILE)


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

    def to_dict(self, covariance_chart, groundtruth_file):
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
            "slamlens_version": __version__,
            "slamlens_git": git_commit(),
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


def write_run_output(run_dir, info, states=None, covariance=None, timing=None, groundtruth=None):
    """Write a run folder (see module docstring). ``states`` may be None only for a failed run.

    ``info`` is a RunInfo; ``covariance`` a CovarianceSeries; ``timing`` a dict; ``groundtruth`` NavStates
    (e.g. a stream's ``groundtruth_states``; written as groundtruth_states.csv when velocity and biases are
    known, else as groundtruth.txt) or a Trajectory (written as groundtruth.txt). Any stale optional file
    from an earlier run in the same folder is removed, so the folder describes exactly this run.
    """
    run_dir = Path(run_dir)
    if info.status not in STATUSES:
        raise ValueError(f"run status '{info.status}' is not one of {', '.join(STATUSES)}")
    if states is None and info.status == "ok":
        raise ValueError("a successful run must have states")
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / INFO_FILE).unlink(missing_ok=True)  # the folder is incomplete until run.json is rewritten
    written = set()
    if states is not None:
        write_states_csv(run_dir / STATES_FILE, states)
        header = f"{info.estimator} timestamp tx ty tz qx qy qz qw"
        write_tum(run_dir / TRAJECTORY_FILE, states.trajectory(), header=header)
        written |= {STATES_FILE, TRAJECTORY_FILE}
    if covariance is not None:
        covariance.validate(str(run_dir / COVARIANCE_FILE))
        with atomic_write(run_dir / COVARIANCE_FILE, "wb") as f:
            np.savez(f, covariance=covariance.covariance, t=covariance.t_ns.astype(np.int64))
        written.add(COVARIANCE_FILE)
    chart = covariance.chart if covariance is not None else None
    finish_run_folder(run_dir, info, written, chart, timing, groundtruth)


def finish_run_folder(run_dir, info, written, covariance_chart, timing, groundtruth):
    """The end of every run folder write: timing.json, the ground truth, removal of stale optional files not in
    ``written`` (a set of file names already in place), and ``run.json`` last.

    ``groundtruth`` as in :func:`write_run_output`, or a path to a states CSV slamlens wrote (e.g. a stream's
    ``groundtruth_states.csv``), copied byte for byte without parsing it, so a long stream's ground truth is
    never held in memory."""
    written = set(written)
    _write_json(run_dir / TIMING_FILE, dict(timing or {}))
    written.add(TIMING_FILE)
    groundtruth_file = None
    if isinstance(groundtruth, (str, Path)):
        groundtruth_file = GROUNDTRUTH_STATES_FILE
        with open(groundtruth, "rb") as src, atomic_write(run_dir / groundtruth_file, "wb") as dst:
            shutil.copyfileobj(src, dst, 1 << 20)
    elif isinstance(groundtruth, NavStates) and groundtruth.is_full:
        groundtruth_file = GROUNDTRUTH_STATES_FILE
        write_states_csv(run_dir / groundtruth_file, groundtruth)
    elif isinstance(groundtruth, (NavStates, Trajectory)):
        groundtruth_file = GROUNDTRUTH_TUM_FILE
        poses = groundtruth.trajectory() if isinstance(groundtruth, NavStates) else groundtruth
        write_tum(run_dir / groundtruth_file, poses, header="ground truth timestamp tx ty tz qx qy qz qw")
    elif groundtruth is not None:
        raise TypeError(f"groundtruth must be NavStates, a Trajectory or a path, got {type(groundtruth).__name__}")
    if groundtruth_file:
        written.add(groundtruth_file)
    for stale in set(OPTIONAL_FILES) - written:
        (run_dir / stale).unlink(missing_ok=True)
    _write_json(run_dir / INFO_FILE, info.to_dict(covariance_chart, groundtruth_file))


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
    """A run folder's ground truth: its states CSV (``.csv``: full states) or its TUM file (poses)."""
    path = Path(path)
    return read_states_csv(path) if path.suffix.lower() == ".csv" else read_tum(path)


def read_run_output(run_dir):
    """Read and validate a run folder; InputFileError names the offending file (and line where it applies)."""
    run_dir = Path(run_dir)
    info = _read_info(run_dir)
    states = read_states_csv(run_dir / STATES_FILE) if (run_dir / STATES_FILE).is_file() else None
    if states is None and info["status"] == "ok":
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
