"""A second front end, tracking the way most current VIO systems do: pyramidal Lucas-Kanade optical flow
(``cv2.calcOpticalFlowPyrLK``) with a forward-backward check frame to frame, KLT from left to right with the
epipolar check for the stereo correspondence, and Shi-Tomasi corners (``cv2.goodFeaturesToTrack``) away from
the tracked ones to keep a target count. Outlier rejection and landmark creation: :class:`StereoFrontend`.

A tracked landmark whose right pixel fails the stereo check is still observed, in the left image only (its
``uv_right`` row is NaN); new landmarks need a stereo pair to be triangulated.
"""

import time

import cv2
import numpy as np

from slamlens.frontend.frame_stats import FrameStats
from slamlens.frontend.images import FrameSkipped
from slamlens.frontend.stereo_check import check_stereo_pairs
from slamlens.frontend.stereo_frontend import StereoFrontend


class KltTracker(StereoFrontend):
    """``process(t_ns, left, right, predicted_T_WB=None) -> FrameObservations`` per stereo pair of 8-bit images."""

    name = "klt"

    def __init__(self, rig, settings):
        super().__init__(rig, settings)
        self._previous = None  # (left image, landmark ids, left pixels) of the last frame
        self._clahe = cv2.createCLAHE(clipLimit=3.0, tileGridSize=(8, 8))
        self._lk = dict(winSize=(settings.klt_window, settings.klt_window), maxLevel=settings.klt_levels,
                        criteria=(cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 30, 0.01))  # fmt: skip

    def flow(self, image_a, image_b, uv_a):
        """Forward-backward KLT: pixels in ``image_b`` and a mask of tracks whose round trip returns within
        ``klt_max_fb_px`` and that stay inside the image."""
        if len(uv_a) == 0:
            return np.empty((0, 2)), np.empty(0, dtype=bool)
        p0 = np.ascontiguousarray(uv_a, dtype=np.float32).reshape(-1, 1, 2)
        p1, st1, _ = cv2.calcOpticalFlowPyrLK(image_a, image_b, p0, None, **self._lk)
        p0r, st2, _ = cv2.calcOpticalFlowPyrLK(image_b, image_a, p1, None, **self._lk)
        uv_b = p1.reshape(-1, 2).astype(float)
        h, w = image_b.shape
        ok = (st1.ravel() == 1) & (st2.ravel() == 1)
        ok &= np.linalg.norm(p0r.reshape(-1, 2) - p0.reshape(-1, 2), axis=1) <= self.settings.klt_max_fb_px
        ok &= (uv_b[:, 0] >= 0) & (uv_b[:, 1] >= 0) & (uv_b[:, 0] <= w - 1) & (uv_b[:, 1] <= h - 1)
        return uv_b, ok

    def stereo(self, left, right, uv_left, stats):
        """Right pixels of ``uv_left`` (NaN rows where KLT or the stereo check fails)."""
        uv_right, ok = self.flow(left, right, uv_left)
        stats.stereo_candidates += int(ok.sum())
        check = check_stereo_pairs(self.rig, uv_left[ok], uv_right[ok], self.settings)
        stats.epipolar_inliers += int(check.epipolar_inlier.sum())
        accepted = np.zeros(len(uv_left), dtype=bool)
        accepted[np.flatnonzero(ok)[check.accepted]] = True
        uv_right = uv_right.copy()
        uv_right[~accepted] = np.nan
        stats.stereo_matches += int(accepted.sum())
        return uv_right

    def detect(self, image, existing, count):
        """Up to ``count`` corners at least ``klt_min_distance_px`` from each other and from ``existing``."""
        if count <= 0:
            return np.empty((0, 2))
        mask = np.full(image.shape, 255, dtype=np.uint8)
        for u, v in np.asarray(existing).reshape(-1, 2):
            cv2.circle(mask, (int(round(u)), int(round(v))), self.settings.klt_min_distance_px, 0, -1)
        corners = cv2.goodFeaturesToTrack(image, count, self.settings.klt_quality, self.settings.klt_min_distance_px,
                                          mask=mask)  # fmt: skip
        return np.empty((0, 2)) if corners is None else corners.reshape(-1, 2).astype(float)

    def process(self, t_ns, left, right, predicted_T_WB=None):
        start = time.perf_counter()
        stats = FrameStats()
        # KLT assumes constant brightness; the two EuRoC cameras differ in exposure (mean gray 145 vs 130 on
        # V1_01), and local histogram equalization lifts the left->right flows passing the checks from ~105 to
        # ~165 of 300 corners on the first frame.
        left, right = self._clahe.apply(left), self._clahe.apply(right)
        if self._previous is not None:
            prev_image, prev_ids, prev_uv = self._previous
            uv, ok = self.flow(prev_image, left, prev_uv)
            ids, uv = prev_ids[ok], uv[ok]
        else:
            ids, uv = np.empty(0, dtype=np.int64), np.empty((0, 2))
        new_left = self.detect(left, uv, self.settings.klt_target_features - len(uv))
        # One left -> right flow for the tracked and the new corners together.
        both_right = self.stereo(left, right, np.vstack([uv, new_left]), stats)
        uv_right, new_right = both_right[:len(uv)], both_right[len(uv):]
        stereo_new = np.isfinite(new_right[:, 0])
        stats.keypoints_left = len(uv) + len(new_left)
        stats.keypoints_right = stats.stereo_candidates
        if len(ids) == 0 and stereo_new.sum() < self.settings.min_stereo_features:
            raise FrameSkipped(f"frame at t={t_ns} ns: no texture to track ({int(stereo_new.sum())} stereo "
                               f"features, need {self.settings.min_stereo_features})")  # fmt: skip
        obs, _ = self.register(t_ns, stats, ids, uv, uv_right, new_left[stereo_new], new_right[stereo_new],
                               predicted_T_WB)  # fmt: skip
        self._previous = (left, obs.landmark_ids, obs.uv_left)
        stats.ms = 1e3 * (time.perf_counter() - start)
        return obs
