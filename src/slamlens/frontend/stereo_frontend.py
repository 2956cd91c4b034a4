"""What both trackers share after data association: the motion check, landmark creation by stereo
triangulation, the landmark <-> frame bookkeeping and the observations written to the stream.

A tracker (BRISK or KLT) finds, per frame, (a) current pixels of landmarks it tracked from the previous frame
and (b) new stereo features; :meth:`StereoFrontend.register` does the rest (P1 Appendix D2).

Poses: ``T_WC0`` is the left camera in the world. With a predicted body pose ``T_WB`` (from the estimator) the
world is the estimator's; without one, the front end runs as stereo visual odometry with ``W = C0`` of the
first frame, chaining the PnP poses so landmark estimates stay in one frame.
"""

from dataclasses import dataclass, field

import numpy as np

from slamlens.frontend.frame_stats import FrameStats
from slamlens.frontend.landmark_map import LandmarkMap
from slamlens.frontend.motion_check import check_motion
from slamlens.frontend.stereo_check import check_stereo_pairs
from slamlens.frontend.stereo_geometry import epipolar_error_px, rays


@dataclass
class FrameObservations:
    """One frame's output: landmark ids, left pixels (N x 2), right pixels (N x 2, NaN rows when unmatched)."""

    index: int
    t_ns: int
    landmark_ids: np.ndarray
    uv_left: np.ndarray
    uv_right: np.ndarray
    T_WC0: np.ndarray
    stats: FrameStats = field(default_factory=FrameStats)

    def __len__(self):
        return self.landmark_ids.size


def origin_of_rows(kept, rejected_stereo, created, n_new):
    """For each output row, where it came from: ``i >= 0`` is tracked match ``i``, ``-(j + 1)`` new feature ``j``.

    Rows are ordered: kept tracked matches, then the accepted candidates (new features, then the current stereo
    pairs of rejected tracked matches)."""
    candidates = np.concatenate([-(np.arange(n_new) + 1), np.flatnonzero(rejected_stereo)]).astype(np.int64)
    return np.concatenate([np.flatnonzero(kept), candidates[created]]).astype(np.int64)


class StereoFrontend:
    """Base class of the trackers: owns the rig, settings, the landmark map and the current pose estimate."""

    def __init__(self, rig, settings):
        self.rig = rig
        self.settings = settings
        self.map = LandmarkMap()
        self.T_WC0 = np.eye(4)
        self.frame_index = 0
        self.previous_count = 0

    def T_WC0_from_body(self, T_WB):
        return None if T_WB is None else np.asarray(T_WB, dtype=float) @ self.rig.T_BC_left

    def register(self, t_ns, stats, tracked_ids, tracked_left, tracked_right, new_left, new_right,
                 predicted_T_WB=None):  # fmt: skip
        """Motion-check the tracked matches, create landmarks from the new stereo features (and from the current
        stereo features of rejected matches), record the observations.

        Returns ``(FrameObservations, origin)``, ``origin`` as in :func:`origin_of_rows`, so the tracker can
        carry its own per-feature data (descriptors) into the next frame."""
        tracked_ids = np.asarray(tracked_ids, dtype=np.int64)
        tracked_left = np.asarray(tracked_left, dtype=float).reshape(-1, 2)
        tracked_right = np.asarray(tracked_right, dtype=float).reshape(-1, 2)
        motion = check_motion(self.rig, self.map.positions_of(tracked_ids), tracked_left, tracked_right,
                              self.settings, self.T_WC0_from_body(predicted_T_WB))  # fmt: skip
        if motion.T_WC0 is not None:
            self.T_WC0 = motion.T_WC0
        kept = motion.inliers
        # A rejected match whose current observation is a stereo pair is still a good new landmark.
        rejected_stereo = ~kept & np.isfinite(tracked_right[:, 0])
        cand_left = np.vstack([np.asarray(new_left, dtype=float).reshape(-1, 2), tracked_left[rejected_stereo]])
        cand_right = np.vstack([np.asarray(new_right, dtype=float).reshape(-1, 2), tracked_right[rejected_stereo]])
        check = check_stereo_pairs(self.rig, cand_left, cand_right, self.settings)
        created = check.accepted
        R, t = self.T_WC0[:3, :3], self.T_WC0[:3, 3]
        new_ids = self.map.create(check.points_C0[created] @ R.T + t)

        ids = np.concatenate([tracked_ids[kept], new_ids])
        uv_left = np.vstack([tracked_left[kept], cand_left[created]])
        uv_right = np.vstack([tracked_right[kept], cand_right[created]])
        self.map.observe(self.frame_index, ids)

        stats.frame, stats.t_ns = self.frame_index, int(t_ns)
        stats.tracked = int(kept.sum())
        stats.rejected = int((~kept).sum())
        stats.previous_landmarks = self.previous_count
        stats.new_landmarks = int(created.sum())
        stats.observations = int(ids.size)
        stats.motion_check = motion.method
        stereo = np.isfinite(uv_right[:, 0])
        if stereo.any():
            residual = epipolar_error_px(self.rig, rays(self.rig.left, uv_left[stereo]),
                                         rays(self.rig.right, uv_right[stereo]))  # fmt: skip
            stats.epipolar_max_px = float(residual.max())
        obs = FrameObservations(index=self.frame_index, t_ns=int(t_ns), landmark_ids=ids, uv_left=uv_left,
                                uv_right=uv_right, T_WC0=self.T_WC0.copy(), stats=stats)  # fmt: skip
        self.frame_index += 1
        self.previous_count = ids.size
        n_new = int(np.asarray(new_left).reshape(-1, 2).shape[0])
        return obs, origin_of_rows(kept, rejected_stereo, created, n_new)
