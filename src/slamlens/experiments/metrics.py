"""Per-run numbers the tables print, read back from run folders."""

import numpy as np

from slamlens.eval import absolute_trajectory_error, drift_vs_distance
from slamlens.io.run_output import read_run_output


def _reference_and_estimate(run_dir):
    out = read_run_output(run_dir)
    truth = out.groundtruth
    if truth is None or out.trajectory is None:
        raise ValueError(f"run {run_dir} has no trajectory or no ground truth")
    ref = truth.trajectory() if hasattr(truth, "trajectory") else truth
    return ref, out.trajectory


def run_ate(run_dir, align="se3"):
    """AteResult of a run folder against its own ground truth."""
    return absolute_trajectory_error(*_reference_and_estimate(run_dir), align)


def run_drift(run_dir, step, align="se3"):
    """DriftResult (P1 Fig. 1) of a run folder."""
    return drift_vs_distance(*_reference_and_estimate(run_dir), step=step, align_method=align)


def mean_or_none(values):
    """The mean of finite values, None when there are none (printed as the papers' "-")."""
    values = [v for v in values if v is not None and np.isfinite(v)]
    return float(np.mean(values)) if values else None


def count_text(ok, total):
    return f"{ok}/{total}"
