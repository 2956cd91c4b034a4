"""Evaluation: association, Umeyama alignment, ATE, RPE, drift vs distance, NEES and Monte Carlo RMSE,
One module per job; the names below are the public API. The run folder every estimator writes is read and
written by ``slamlens.io.run_output``; the state series it holds (NavStates, read/write_states_csv,
seconds_to_ns) live in ``slamlens.io.states``."""

from slamlens.eval.alignment import ALIGNMENTS, Alignment, align, umeyama, yaw_alignment
from slamlens.eval.association import associate, associate_indices, match_timestamps
from slamlens.eval.ate import AteResult, PoseErrors, absolute_trajectory_error, pose_errors
from slamlens.eval.chart_conversion import chart_change_jacobian, convert_covariance
from slamlens.eval.drift import DriftResult, drift_vs_distance
from slamlens.eval.monte_carlo import MonteCarloResult, RunErrors, monte_carlo, monte_carlo_from_dirs, run_errors
from slamlens.eval.nees import average_last, average_nees, nees, nees_band, rmse_over_runs, rmse_per_axis
from slamlens.eval.rpe import RpeResult, relative_pose_error
from slamlens.eval.state_error import state_errors

__all__ = [
    "ALIGNMENTS", "Alignment", "align", "umeyama", "yaw_alignment",
    "associate", "associate_indices", "match_timestamps",
    "chart_change_jacobian", "convert_covariance",
    "AteResult", "PoseErrors", "absolute_trajectory_error", "pose_errors",
    "DriftResult", "drift_vs_distance",
    "MonteCarloResult", "RunErrors", "monte_carlo", "monte_carlo_from_dirs", "run_errors",
    "average_last", "average_nees", "nees", "nees_band", "rmse_over_runs", "rmse_per_axis",
    "RpeResult", "relative_pose_error",
    "state_errors",
]  # fmt: skip
