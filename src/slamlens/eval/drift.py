"""Drift against distance travelled (P1 Fig. 1): after alignment, the translation and rotation error of the
estimate at the poses where the distance travelled along the reference first reaches 0, step, 2 step, ...
(P1 samples every 5 m)."""

from dataclasses import dataclass

import numpy as np

from slamlens.eval.ate import absolute_trajectory_error
from slamlens.eval.rpe import path_lengths


@dataclass
class DriftResult:
    step_m: float
    distance_m: np.ndarray  # (K,) distance travelled along the reference at each sample
    t: np.ndarray  # (K,) timestamps of the samples
    translation_m: np.ndarray  # (K,) position error at each sample
    rotation_deg: np.ndarray  # (K,) rotation error at each sample; None for a positions-only reference
    align: str

    def to_dict(self):
        rotation = [None] * len(self.t) if self.rotation_deg is None else [float(r) for r in self.rotation_deg]
        return {
            "metric": "drift",
            "step_m": self.step_m,
            "align": self.align,
            "samples": [
                {"distance_m": float(d), "t": float(t), "translation_m": float(e), "rotation_deg": r}
                for d, t, e, r in zip(self.distance_m, self.t, self.translation_m, rotation)
            ],
        }


def sample_indices(distance, step):
    """Index of the first pose whose travelled distance reaches each multiple of ``step`` (0, step, ...)."""
    if not step > 0:
        raise ValueError(f"drift step must be a positive distance in metres, got {step}")
    marks = np.arange(0.0, distance[-1] + 1e-12, step)
    return np.searchsorted(distance, marks, side="left")


def drift_vs_distance(ref, est, step=5.0, align_method="se3", max_diff=0.01):
    """P1 Fig. 1 drift curve of ``est`` against ``ref`` (Trajectory objects)."""
    ate = absolute_trajectory_error(ref, est, align_method, max_diff)
    distance = path_lengths(ate.ref.p)
    idx = sample_indices(distance, step)
    return DriftResult(
        step_m=float(step),
        distance_m=distance[idx],
        t=ate.errors.t[idx],
        translation_m=ate.errors.translation_m[idx],
        rotation_deg=None if ate.errors.rotation_deg is None else ate.errors.rotation_deg[idx],
        align=align_method,
    )
