"""Monte Carlo consistency of run folders: per-run errors against ground truth, then P2 eqs. 26-27 over runs.

A run contributes its frames that have a covariance; they are paired with ground truth by timestamp
(evo-like nearest stamp within ``max_diff``). Runs are combined on the epochs they all share (same ns stamp;
runs of one simulation share their frame times). Only successful runs count: status "ok" and a final position
error of at most ``max_final_position_error`` metres (P2 uses 100 m).
"""

from dataclasses import dataclass, field
from functools import reduce
from pathlib import Path

import numpy as np

from slamlens.eval.association import associate_indices
from slamlens.eval.ate import NO_ORIENTATION
from slamlens.eval.nees import average_last, average_nees, nees_band, rmse_over_runs, rmse_per_axis
from slamlens.io.run_output import COMPLETED, INFO_FILE, read_json_object, read_run_output
from slamlens.eval.state_error import ACCEL_BIAS, GYRO_BIAS, ORIENTATION, POSE, POSITION, state_errors
from slamlens.io.errors import InputFileError
from slamlens.io.states import NavStates, read_groundtruth, states_from_trajectory
from slamlens.io.tum import Trajectory

NEES_COMPONENTS = {"position": POSITION, "orientation": ORIENTATION, "pose": POSE}
RMSE_COMPONENTS = {"position": POSITION, "orientation": ORIENTATION, "gyro_bias": GYRO_BIAS, "accel_bias": ACCEL_BIAS}


@dataclass
class RunErrors:
    """One run's errors at its covariance epochs: ``errors`` (N, 15) in the chart of ``covariance`` (N, 15, 15)."""

    directory: Path
    t_ns: np.ndarray
    errors: np.ndarray
    covariance: np.ndarray
    chart: str
    full_truth: bool  # ground truth had velocity and biases (a states CSV, not a TUM file)
    ok: bool
    final_position_error_m: float


def _pose_only_truth(poses, est):
    """Full NavStates from poses-only ground truth: velocity and biases copied from the estimate (unused, flagged)."""
    return NavStates(t_ns=poses.t_ns, p=poses.p, q_wxyz=poses.q_wxyz, v=est.v.copy(), b_g=est.b_g.copy(),
                     b_a=est.b_a.copy())  # fmt: skip


def run_errors(run_dir, groundtruth=None, max_diff=0.01):
    """RunErrors of a run folder against ``groundtruth`` (a path to a TUM file or states CSV; default: the run's
    own ground truth)."""
    run = read_run_output(run_dir)
    truth = read_groundtruth(groundtruth) if groundtruth is not None else run.groundtruth
    if truth is None:
        raise InputFileError(run.directory, "run has no ground truth: pass one with --ref")
    if not truth.has_orientation:
        raise InputFileError(run.directory, f"NEES needs the true orientation, and {NO_ORIENTATION} (the ATE "
                                            "of the positions is available: slamlens evaluate ate)")  # fmt: skip
    if isinstance(truth, Trajectory):  # a run folder's groundtruth.txt
        truth = states_from_trajectory(truth)
    if run.covariance is None or run.states is None:
        raise InputFileError(run.directory, "run has no covariance.npz or states.csv, so no NEES")
    _, i_states, i_cov = np.intersect1d(run.states.t_ns, run.covariance.t_ns, return_indices=True)
    est = run.states.select(i_states)
    covariance = run.covariance.covariance[i_cov]
    i_truth, i_est = associate_indices(truth.t, est.t, max_diff)
    if i_est.size == 0:
        raise InputFileError(run.directory, f"no covariance epoch has ground truth within {max_diff} s")
    est, covariance = est.select(i_est), covariance[i_est]
    full_truth = truth.is_full
    truth = truth.select(i_truth) if full_truth else _pose_only_truth(truth.select(i_truth), est)
    chart = run.covariance.chart
    return RunErrors(
        directory=run.directory, t_ns=est.t_ns, errors=state_errors(truth, est, chart), covariance=covariance,
        chart=chart, full_truth=full_truth, ok=run.info["status"] in COMPLETED,
        final_position_error_m=float(np.linalg.norm(truth.p[-1] - est.p[-1])),
    )  # fmt: skip


@dataclass
class MonteCarloResult:
    t: np.ndarray  # (K,) seconds since the first common epoch
    nees: dict  # component -> (K,) run-averaged NEES (P2 eq. 26)
    rmse: dict  # component -> (K,) RMSE over runs (P2 eq. 27); orientation in radians
    rmse_axes: dict  # component -> (K, 3) per-axis RMSE over runs
    band: dict  # component -> (low, high) two-sided 95 % band of the averaged NEES
    runs: int
    successful: int
    charts: list
    excluded: list = field(default_factory=list)  # (directory, reason) of runs left out

    def summary(self, last_seconds=10.0):
        """P2 Table 2 numbers: each series averaged over the last ``last_seconds``, with band and counts."""
        out = {"runs": self.runs, "successful": self.successful, "charts": self.charts,
               "averaged_over_last_s": last_seconds}  # fmt: skip
        for name, series in self.nees.items():
            out[f"nees_{name}"] = average_last(self.t, series, last_seconds)
            out[f"nees_{name}_band95"] = list(self.band[name])
        for name, series in self.rmse.items():
            value = average_last(self.t, series, last_seconds)
            out[f"rmse_{name}"] = float(np.degrees(value)) if name == "orientation" else value
        out["rmse_orientation_unit"] = "deg"
        out["excluded"] = [{"run": str(d), "reason": r} for d, r in self.excluded]
        return out


def monte_carlo(runs, max_final_position_error=100.0, confidence=0.95, excluded=()):
    """Combine RunErrors of Monte Carlo runs (see module docstring); ValueError if none is successful.

    ``excluded`` lists (directory, reason) of runs already left out (e.g. failed before writing states).
    """
    total = len(runs) + len(excluded)
    kept, excluded = [], list(excluded)
    for run in runs:
        if not run.ok:
            excluded.append((run.directory, "run.json status says it did not complete"))
        elif not run.final_position_error_m <= max_final_position_error:
            excluded.append((run.directory, f"final position error {run.final_position_error_m:.1f} m > "
                                            f"{max_final_position_error} m"))  # fmt: skip
        else:
            kept.append(run)
    if not kept:
        raise ValueError(f"none of the {total} runs is successful: " + "; ".join(r for _, r in excluded))
    common = reduce(np.intersect1d, [r.t_ns for r in kept])
    if common.size == 0:
        raise ValueError("the successful runs share no epoch (different frame times?)")
    picks = [np.searchsorted(r.t_ns, common) for r in kept]
    errors = np.array([r.errors[i] for r, i in zip(kept, picks)])
    covariances = np.array([r.covariance[i] for r, i in zip(kept, picks)])
    rmse_names = RMSE_COMPONENTS if all(r.full_truth for r in kept) else {
        k: v for k, v in RMSE_COMPONENTS.items() if k in ("position", "orientation")}  # fmt: skip
    return MonteCarloResult(
        t=(common - common[0]).astype(np.float64) * 1e-9,
        nees={k: average_nees(errors, covariances, idx) for k, idx in NEES_COMPONENTS.items()},
        rmse={k: rmse_over_runs(errors, idx) for k, idx in rmse_names.items()},
        rmse_axes={k: rmse_per_axis(errors, idx) for k, idx in rmse_names.items()},
        band={k: nees_band(idx.size, len(kept), confidence) for k, idx in NEES_COMPONENTS.items()},
        runs=total,
        successful=len(kept),
        charts=sorted({r.chart for r in kept}),
        excluded=excluded,
    )


def monte_carlo_from_dirs(run_dirs, groundtruth=None, max_diff=0.01, max_final_position_error=100.0,
                          confidence=0.95):  # fmt: skip
    """monte_carlo() of run folders; runs whose run.json says "failed" or "interrupted" are counted and excluded
    (a "degraded" run completed: the estimator doubts itself, but P2's success criterion is the final error)."""
    runs, excluded = [], []
    for run_dir in run_dirs:
        info = read_json_object(Path(run_dir) / INFO_FILE)
        if info.get("status") not in COMPLETED:
            excluded.append((Path(run_dir), f"run.json status is '{info.get('status')}': {info.get('message', '')}"))
        else:
            runs.append(run_errors(run_dir, groundtruth, max_diff))
    return monte_carlo(runs, max_final_position_error, confidence, excluded)
