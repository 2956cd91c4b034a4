"""A second front end, tracking the way most current VIO systems do: pyramidal Lucas-Kanade optical flow
(``cv2.calcOpticalFlowPyrLK``) with a forward-backward check frame to frame, KLT from left to right with the
epipolar check for the stereo correspondence, and Shi-Tomasi corners (``cv2.goodFeaturesToTrack``) detected only
in the grid cells that have too few tracked ones. Outlier rejection and landmark creation: :class:`StereoFrontend`.

A tracked landmark whose right pixel fails the stereo check is still observed, in the left image only (its
``uv_right`` row is NaN); new landmarks need a stereo pair to be triangulated.

Cost (``benchmarks/frontend_speed.py``): the flows dominate, and a flow's cost grows with the window area, the
pyramid levels and the iterations per point. Every flow therefore starts from a prediction — the previous pixel
frame to frame, the previous disparity left to right, the original pixel on the way back — so that few levels and
iterations converge: only the frame-to-frame flow and the new corners' left -> right flow (started at the frame's
typical disparity) search the whole pyramid, a track's left -> right flow one level, the way back none. The
Python binding cannot take a prebuilt pyramid (each call builds its own, ~0.2 ms), so the flows are not merged
further.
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
        self._previous = None  # (left image, landmark ids, left pixels, right pixels) of the last frame
        self._short_after = None  # per grid cell: its corner count after a search that came back short, else -1
        self._searched_at = None  # per grid cell: the frame of its last search
        clahe = settings.klt_equalization == "clahe"
        self._clahe = cv2.createCLAHE(clipLimit=3.0, tileGridSize=(8, 8)) if clahe else None
        window = (settings.klt_window, settings.klt_window)
        criteria = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, settings.klt_iterations, 0.01)
        self._lk = {levels: dict(winSize=window, maxLevel=levels, criteria=criteria)
                    for levels in {settings.klt_levels, settings.klt_stereo_levels, settings.klt_back_levels}}

    def equalize(self, image):
        """KLT assumes constant brightness, but the two EuRoC cameras differ in exposure (mean gray 145 vs 130 on
        V1_01) and each camera's exposure drifts: equalizing every image's histogram (``klt_equalization``) lifts
        the stereo matches on the real frames from 79 to ~200 per frame."""
        if self.settings.klt_equalization == "global":
            return cv2.equalizeHist(image)
        return self._clahe.apply(image) if self._clahe is not None else image

    def flow(self, image_a, image_b, uv_a, guess_b=None, levels=None):
        """Forward-backward KLT: pixels in ``image_b`` and a mask of tracks whose round trip returns within
        ``klt_max_fb_px`` and that stay inside the image. ``guess_b``: predicted pixels in ``image_b``;
        ``levels``: pyramid levels of the forward flow (default ``klt_levels``)."""
        if len(uv_a) == 0:
            return np.empty((0, 2)), np.empty(0, dtype=bool)
        lk = self._lk[self.settings.klt_levels if levels is None else levels]
        p0 = np.ascontiguousarray(uv_a, dtype=np.float32).reshape(-1, 1, 2)
        if guess_b is None:
            p1, st1, _ = cv2.calcOpticalFlowPyrLK(image_a, image_b, p0, None, **lk)
        else:
            p1 = np.ascontiguousarray(guess_b, dtype=np.float32).reshape(-1, 1, 2)
            p1, st1, _ = cv2.calcOpticalFlowPyrLK(image_a, image_b, p0, p1, flags=cv2.OPTFLOW_USE_INITIAL_FLOW,
                                                  **lk)  # fmt: skip
        uv_b = p1.reshape(-1, 2).astype(float)
        h, w = image_b.shape
        # The way back starts at the answer, so a level or none above the image is enough to see a track that fails.
        p0r, st2, _ = cv2.calcOpticalFlowPyrLK(image_b, image_a, p1, p0.copy(), flags=cv2.OPTFLOW_USE_INITIAL_FLOW,
                                               **self._lk[self.settings.klt_back_levels])  # fmt: skip
        ok = (st1.ravel() == 1) & (st2.ravel() == 1)
        ok &= np.linalg.norm(p0r.reshape(-1, 2) - p0.reshape(-1, 2), axis=1) <= self.settings.klt_max_fb_px
        ok &= (uv_b[:, 0] >= 0) & (uv_b[:, 1] >= 0) & (uv_b[:, 0] <= w - 1) & (uv_b[:, 1] <= h - 1)
        return uv_b, ok

    def stereo(self, left, right, uv_left, guess_right, close_guess, stats):
        """Right pixels of ``uv_left`` (NaN rows where KLT or the stereo check fails), KLT started at
        ``guess_right``; the rows of ``close_guess`` (a track's own last disparity) search ``klt_stereo_levels``
        pyramid levels, the others (the frame's typical disparity) ``klt_levels``."""
        uv_right = np.full((len(uv_left), 2), np.nan)
        ok = np.zeros(len(uv_left), dtype=bool)
        groups = [close_guess, ~close_guess] if self.settings.klt_stereo_levels != self.settings.klt_levels else [
            np.ones(len(uv_left), dtype=bool)]
        for rows, levels in zip(groups, (self.settings.klt_stereo_levels, self.settings.klt_levels)):
            if rows.any():
                uv_right[rows], ok[rows] = self.flow(left, right, uv_left[rows], guess_right[rows], levels)
        stats.stereo_candidates += int(ok.sum())
        check = check_stereo_pairs(self.rig, uv_left[ok], uv_right[ok], self.settings)
        stats.epipolar_inliers += int(check.epipolar_inlier.sum())
        accepted = np.zeros(len(uv_left), dtype=bool)
        accepted[np.flatnonzero(ok)[check.accepted]] = True
        uv_right[~accepted] = np.nan
        stats.stereo_matches += int(accepted.sum())
        return uv_right

    def detect(self, image, existing):
        """New corners in the grid cells (``klt_grid_columns`` x ``klt_grid_rows``) holding fewer than their share of
        ``klt_target_features``, at least ``klt_min_distance_px`` from each other and from ``existing``; each cell
        is searched alone (Shi-Tomasi's eigenvalue image costs per pixel searched). A cell whose last search came
        back short is searched again only once it has lost a corner since, or after ``klt_retry_frames``: a
        textureless cell would otherwise be searched in vain every frame."""
        s = self.settings
        cols, rows = s.klt_grid_columns, s.klt_grid_rows
        h, w = image.shape
        per_cell = -(-s.klt_target_features // (cols * rows))
        existing = np.asarray(existing, dtype=float).reshape(-1, 2)
        cell_u = np.clip((existing[:, 0] * cols / w).astype(int), 0, cols - 1)
        cell_v = np.clip((existing[:, 1] * rows / h).astype(int), 0, rows - 1)
        counts = np.bincount(cell_v * cols + cell_u, minlength=cols * rows)
        budget = s.klt_target_features - len(existing)
        if self._short_after is None:
            self._short_after = np.full(cols * rows, -1)
            self._searched_at = np.full(cols * rows, -s.klt_retry_frames)
        due = (counts < self._short_after) | (self.frame_index - self._searched_at >= s.klt_retry_frames)
        cells = np.flatnonzero((counts < per_cell) & due)
        if budget <= 0 or cells.size == 0:
            return np.empty((0, 2))
        r, c = np.divmod(cells, cols)
        bounds = np.stack([r * h // rows, (r + 1) * h // rows, c * w // cols, (c + 1) * w // cols], axis=1)
        mask = np.full(image.shape, 255, dtype=np.uint8)
        # Only the corners that reach into a searched cell are drawn into the mask (a corner's circle is small).
        centers = np.rint(existing).astype(int)
        center_u, center_v = centers[:, None, 0], centers[:, None, 1]
        gap_u = np.maximum(np.maximum(bounds[None, :, 2] - center_u, center_u - bounds[None, :, 3]), 0)
        gap_v = np.maximum(np.maximum(bounds[None, :, 0] - center_v, center_v - bounds[None, :, 1]), 0)
        reaches = ((gap_u**2 + gap_v**2) <= (s.klt_min_distance_px + 1) ** 2).any(axis=1)
        for u, v in centers[reaches].tolist():
            cv2.circle(mask, (u, v), s.klt_min_distance_px, 0, -1)
        found = []
        for cell, (v0, v1, u0, u1) in zip(cells.tolist(), bounds.tolist()):
            if budget <= 0:
                break
            want = min(per_cell - int(counts[cell]), budget)
            corners = cv2.goodFeaturesToTrack(image[v0:v1, u0:u1], want, s.klt_quality, s.klt_min_distance_px,
                                              mask=mask[v0:v1, u0:u1])  # fmt: skip
            n = 0 if corners is None else len(corners)
            self._searched_at[cell] = self.frame_index
            self._short_after[cell] = int(counts[cell]) + n if n < want else -1
            if n:
                found.append(corners.reshape(-1, 2) + (u0, v0))
                budget -= n
        return np.vstack(found).astype(float) if found else np.empty((0, 2))

    def process(self, t_ns, left, right, predicted_T_WB=None):
        start = time.perf_counter()
        stats = FrameStats()
        left, right = self.equalize(left), self.equalize(right)
        if self._previous is not None:
            prev_image, prev_ids, prev_uv, prev_right = self._previous
            uv, ok = self.flow(prev_image, left, prev_uv)
            ids, uv, disparity = prev_ids[ok], uv[ok], (prev_right - prev_uv)[ok]
        else:
            ids, uv, disparity = np.empty(0, dtype=np.int64), np.empty((0, 2)), np.empty((0, 2))
        new_left = self.detect(left, uv)
        # The right pixel is predicted by the track's last disparity, else by the median disparity of the frame.
        known = np.isfinite(disparity[:, 0])
        typical = np.median(disparity[known], axis=0) if known.any() else np.zeros(2)
        disparity[~known] = typical
        guess = np.vstack([uv + disparity, new_left + typical])
        close_guess = np.concatenate([known, np.zeros(len(new_left), dtype=bool)])
        both_right = self.stereo(left, right, np.vstack([uv, new_left]), guess, close_guess, stats)
        uv_right, new_right = both_right[:len(uv)], both_right[len(uv):]
        stereo_new = np.isfinite(new_right[:, 0])
        stats.keypoints_left = len(uv) + len(new_left)
        stats.keypoints_right = stats.stereo_candidates
        if len(ids) == 0 and stereo_new.sum() < self.settings.min_stereo_features:
            raise FrameSkipped(f"frame at t={t_ns} ns: no texture to track ({int(stereo_new.sum())} stereo "
                               f"features, need {self.settings.min_stereo_features})")  # fmt: skip
        obs, _ = self.register(t_ns, stats, ids, uv, uv_right, new_left[stereo_new], new_right[stereo_new],
                               predicted_T_WB)  # fmt: skip
        self._previous = (left, obs.landmark_ids, obs.uv_left, obs.uv_right)
        stats.ms = 1e3 * (time.perf_counter() - start)
        return obs
