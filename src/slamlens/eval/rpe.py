"""Relative pose error (RPE) per travelled distance.

Pose pairs (i, j) are consecutive segments of the reference path: starting at i = 0, j is the first pose at
which the distance travelled along the reference since i reaches ``delta`` metres, then i = j (evo's
``filter_pairs_by_path`` with consecutive pairs and ``pairs_from_reference``). For each pair, with reference
poses Q and estimated poses P, the error is ``E = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j)``; its translation norm [m]
and rotation angle [deg] are reported, and the translation error per metre travelled [%].
"""

from dataclasses import dataclass

import numpy as np

from slamlens.eval.alignment import align
from slamlens.eval.association import associate
from slamlens.eval.ate import NO_ORIENTATION
from slamlens.eval.statistics import rmse, summary
from slamlens.lie import rotation_angles, rotations_from_quaternions


def path_lengths(p):
    """(N,) distance travelled along the positions p (N, 3), from the first one."""
    steps = np.linalg.norm(np.diff(p, axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(steps)])


def segment_pairs(distance, delta):
    """Consecutive index pairs (i, j) whose travelled distance first reaches ``delta`` (see module docstring)."""
    if not delta > 0:
        raise ValueError(f"RPE delta must be a positive distance in metres, got {delta}")
    pairs = []
    i = 0
    while True:
        j = int(np.searchsorted(distance, distance[i] + delta, side="left"))
        if j >= distance.size:
            return np.array(pairs, dtype=int).reshape(-1, 2)
        pairs.append((i, j))
        i = j


def homogeneous(trajectory):
    """(N, 4, 4) matrices T_WB of a trajectory."""
    T = np.tile(np.eye(4), (len(trajectory), 1, 1))
    T[:, :3, :3] = rotations_from_quaternions(trajectory.q_wxyz)
    T[:, :3, 3] = trajectory.p
    return T


def relative(T, pairs):
    """(M, 4, 4) relative motions T_i^-1 T_j for the index pairs."""
    return np.linalg.inv(T[pairs[:, 0]]) @ T[pairs[:, 1]]


@dataclass
class RpeResult:
    delta_m: float
    pairs: np.ndarray  # (M, 2) indices into the associated trajectories
    segment_length_m: np.ndarray  # (M,) distance travelled along the reference in each segment
    translation_m: np.ndarray  # (M,)
    rotation_deg: np.ndarray  # (M,)
    align: str

    @property
    def translation_rmse_m(self):
        return rmse(self.translation_m)

    @property
    def rotation_rmse_deg(self):
        return rmse(self.rotation_deg)

    @property
    def translation_percent(self):
        """Mean translation error per distance travelled, in percent."""
        return float(100.0 * np.mean(self.translation_m / self.segment_length_m))

    def to_dict(self):
        return {
            "metric": "rpe",
            "delta_m": self.delta_m,
            "align": self.align,
            "pairs": int(self.pairs.shape[0]),
            "translation_rmse_m": self.translation_rmse_m,
            "rotation_rmse_deg": self.rotation_rmse_deg,
            "translation_percent_of_distance": self.translation_percent,
            "translation_m": summary(self.translation_m),
            "rotation_deg": summary(self.rotation_deg),
        }


def relative_pose_error(ref, est, delta=1.0, align_method="none", max_diff=0.01):
    """RPE over segments of ``delta`` metres of the reference path (Trajectory objects)."""
    if not ref.has_orientation:
        raise ValueError(f"RPE compares relative poses: {NO_ORIENTATION}; use the ATE (translation error)")
    ref_a, est_a = associate(ref, est, max_diff)
    est_a = align(ref_a, est_a, align_method).apply(est_a)
    distance = path_lengths(ref_a.p)
    pairs = segment_pairs(distance, delta)
    if pairs.shape[0] == 0:
        raise ValueError(f"the reference travels only {distance[-1]:.3f} m, less than one RPE segment of {delta} m")
    T_ref, T_est = homogeneous(ref_a), homogeneous(est_a)
    E = np.linalg.inv(relative(T_ref, pairs)) @ relative(T_est, pairs)
    return RpeResult(
        delta_m=float(delta),
        pairs=pairs,
        segment_length_m=distance[pairs[:, 1]] - distance[pairs[:, 0]],
        translation_m=np.linalg.norm(E[:, :3, 3], axis=1),
        rotation_deg=np.degrees(rotation_angles(E[:, :3, :3])),
        align=align_method,
    )
