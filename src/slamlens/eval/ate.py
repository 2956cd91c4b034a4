"""Absolute trajectory error (ATE) as P1 Table I reports it: after Umeyama alignment, the RMSE of the
translation error [m] and of the rotation error angle [deg] over the associated poses.

Per pose k, with the aligned estimate (R_k, p_k) and the reference (R*_k, p*_k):
``e_t = || p*_k - p_k ||`` and ``e_r = | Log(R*_k^T R_k) |`` (evo's APE ``translation_part`` and
``rotation_angle_deg``; the angle does not depend on which side the rotation error is taken).

A reference with positions only (EuRoC's Leica ground truth) has a translation error and no rotation error
(``rotation_deg`` and ``rotation_rmse_deg`` None, ``to_dict`` says why); the alignments use positions only.
"""

from dataclasses import dataclass

import numpy as np

from slamlens.eval.alignment import Alignment, align
from slamlens.eval.association import associate
from slamlens.eval.statistics import rmse, summary
from slamlens.lie import rotation_angles, rotations_from_quaternions


NO_ORIENTATION = "the reference holds positions only (no orientations)"


@dataclass
class PoseErrors:
    """Per-pose errors of an aligned estimate against its reference, both associated pose by pose."""

    t: np.ndarray  # (N,) reference timestamps [s]
    translation_m: np.ndarray  # (N,) || p_ref - p_est ||
    rotation_deg: np.ndarray  # (N,) rotation error angle; None when either side has positions only


def pose_errors(ref, est):
    """Translation [m] and rotation [deg] error of each pose pair of two associated trajectories."""
    if len(ref) != len(est):
        raise ValueError(f"trajectories are not associated: {len(ref)} and {len(est)} poses")
    translation = np.linalg.norm(ref.p - est.p, axis=1)
    if not (ref.has_orientation and est.has_orientation):
        return PoseErrors(t=ref.t.copy(), translation_m=translation, rotation_deg=None)
    R_ref = rotations_from_quaternions(ref.q_wxyz)
    R_est = rotations_from_quaternions(est.q_wxyz)
    rotation = np.degrees(rotation_angles(np.einsum("nji,njk->nik", R_ref, R_est)))
    return PoseErrors(t=ref.t.copy(), translation_m=translation, rotation_deg=rotation)


@dataclass
class AteResult:
    translation_rmse_m: float
    rotation_rmse_deg: float
    alignment: Alignment
    errors: PoseErrors
    ref: object  # the associated reference Trajectory
    est_aligned: object  # the associated, aligned estimate Trajectory
    max_diff: float

    def to_dict(self):
        """A JSON-ready summary (statistics of both error series and the alignment)."""
        return {
            "metric": "ate",
            "align": self.alignment.method,
            "max_diff_s": self.max_diff,
            "pairs": int(self.errors.t.size),
            "translation_rmse_m": self.translation_rmse_m,
            "rotation_rmse_deg": self.rotation_rmse_deg,
            "translation_m": summary(self.errors.translation_m),
            "rotation_deg": None if self.errors.rotation_deg is None else summary(self.errors.rotation_deg),
            **({} if self.errors.rotation_deg is not None else {"rotation_skipped": NO_ORIENTATION}),
            "alignment": {"scale": self.alignment.s, "R": self.alignment.R.tolist(), "t": self.alignment.t.tolist()},
        }


def absolute_trajectory_error(ref, est, align_method="se3", max_diff=0.01):
    """ATE of ``est`` against ``ref`` (Trajectory objects): associate, align, then RMSE of the pose errors."""
    ref_a, est_a = associate(ref, est, max_diff)
    alignment = align(ref_a, est_a, align_method)
    est_aligned = alignment.apply(est_a)
    errors = pose_errors(ref_a, est_aligned)
    return AteResult(
        translation_rmse_m=rmse(errors.translation_m),
        rotation_rmse_deg=None if errors.rotation_deg is None else rmse(errors.rotation_deg),
        alignment=alignment,
        errors=errors,
        ref=ref_a,
        est_aligned=est_aligned,
        max_diff=max_diff,
    )
