"""P1's front end (Sec. VI-A, Appendix D2): BRISK in both images, brute-force Hamming stereo matching with an
epipolar check (only stereo-matched keypoints are kept), frame-to-frame matching with the four-way consistency
check, then the motion check and landmark creation of :class:`StereoFrontend`.

Four-way check: a feature k of the previous stereo frame S1 (left descriptor L1k, right R1k) and a stereo feature
m of S2 (L2m, R2m) are the same landmark only if L1k <-> L2m and R1k <-> R2m are both mutual-best matches; the
stereo links L1k <-> R1k and L2m <-> R2m close the square.
"""

import time

import cv2
import numpy as np

from slamlens.frontend.descriptor_matching import mutual_best, window_pairs
from slamlens.frontend.frame_stats import FrameStats
from slamlens.frontend.images import FrameSkipped
from slamlens.frontend.stereo_check import check_stereo_pairs
from slamlens.frontend.stereo_geometry import rays, rectified_rows
from slamlens.frontend.stereo_frontend import StereoFrontend


class BriskTracker(StereoFrontend):
    """``process(t_ns, left, right, predicted_T_WB=None) -> FrameObservations`` per stereo pair of 8-bit images."""

    name = "brisk"

    def __init__(self, rig, settings):
        super().__init__(rig, settings)
        self.detector = cv2.BRISK_create(thresh=settings.brisk_threshold, octaves=settings.brisk_octaves)
        self._previous = None  # (ids, uv_left, uv_right, desc_left, desc_right) of the last frame's landmarks

    def detect(self, image):
        keypoints, desc = self.detector.detectAndCompute(image, None)
        uv = cv2.KeyPoint_convert(keypoints).astype(float).reshape(-1, 2) if keypoints else np.empty((0, 2))
        return uv, desc if desc is not None else np.empty((0, self.detector.descriptorSize()), np.uint8)

    def stereo_features(self, left, right, stats):
        """Stereo-matched keypoints: ``(uv_left, uv_right, desc_left, desc_right)``."""
        uv_l, d_l = self.detect(left)
        uv_r, d_r = self.detect(right)
        stats.keypoints_left, stats.keypoints_right = len(uv_l), len(uv_r)
        # Candidates: right keypoints within twice the epipolar threshold of the left one's rectified row.
        rows_l, rows_r = rectified_rows(self.rig, rays(self.rig.left, uv_l), rays(self.rig.right, uv_r))
        rows_l, rows_r = np.nan_to_num(rows_l, nan=np.inf), np.nan_to_num(rows_r, nan=-np.inf)
        pairs = window_pairs(rows_l, rows_r, 2.0 * self.settings.max_epipolar_px)
        i, j = mutual_best(d_l, d_r, self.settings.max_hamming, pairs=pairs)
        check = check_stereo_pairs(self.rig, uv_l[i], uv_r[j], self.settings)
        stats.stereo_candidates = int(i.size)
        stats.epipolar_inliers = int(check.epipolar_inlier.sum())
        stats.stereo_matches = int(check.accepted.sum())
        i, j = i[check.accepted], j[check.accepted]
        return uv_l[i], uv_r[j], d_l[i], d_r[j]

    def four_way_matches(self, uv_l, uv_r, d_l, d_r):
        """Pairs ``(k, m)``: previous landmark k and current stereo feature m agreeing in both images."""
        prev_ids, prev_l, prev_r, prev_dl, prev_dr = self._previous
        radius = self.settings.max_track_motion_px

        def near(a, b):
            a, b = a.astype(np.float32), b.astype(np.float32)
            du = a[:, None, 0] - b[None, :, 0]
            dv = a[:, None, 1] - b[None, :, 1]
            return du * du + dv * dv <= np.float32(radius * radius)

        kl, ml = mutual_best(prev_dl, d_l, self.settings.max_hamming, near(prev_l, uv_l))
        kr, mr = mutual_best(prev_dr, d_r, self.settings.max_hamming, near(prev_r, uv_r))
        left_match = np.full(len(prev_ids), -1, dtype=np.int64)
        left_match[kl] = ml
        agree = left_match[kr] == mr
        return kr[agree], mr[agree]

    def process(self, t_ns, left, right, predicted_T_WB=None):
        start = time.perf_counter()
        stats = FrameStats()
        uv_l, uv_r, d_l, d_r = self.stereo_features(left, right, stats)
        if len(uv_l) < self.settings.min_stereo_features:
            raise FrameSkipped(f"frame at t={t_ns} ns: no texture to track ({len(uv_l)} stereo features, need "
                               f"{self.settings.min_stereo_features})")  # fmt: skip
        if self._previous is not None and len(self._previous[0]):
            k, m = self.four_way_matches(uv_l, uv_r, d_l, d_r)
        else:
            k = m = np.empty(0, dtype=np.int64)
        is_new = np.ones(len(uv_l), dtype=bool)
        is_new[m] = False
        obs, origin = self.register(t_ns, stats, self._previous[0][k] if k.size else k, uv_l[m], uv_r[m],
                                    uv_l[is_new], uv_r[is_new], predicted_T_WB)  # fmt: skip
        # Current-frame feature index of each output row, to keep its descriptors for the next frame.
        rows = np.where(origin >= 0, m[np.maximum(origin, 0)] if m.size else 0,
                        np.flatnonzero(is_new)[np.maximum(-origin - 1, 0)] if is_new.any() else 0)
        self._previous = (obs.landmark_ids, uv_l[rows], uv_r[rows], d_l[rows], d_r[rows])
        stats.ms = 1e3 * (time.perf_counter() - start)
        return obs
