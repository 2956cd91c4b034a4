"""How well a front end tracks: per-frame stereo matches, track lengths, epipolar residuals, and on a rendered
folder each observation's pixel error against the true projection of the scene point it follows.

The scene point of a track is where its first left pixel's ray, cast from the true camera pose of that frame,
meets the rendered scene (room and boxes of ``render.yaml``, :mod:`slamlens.sim.raycast`); every later left
pixel and every right pixel is compared with that point's projection through the C++ camera model at the true
poses. So the errors measure drift, mismatches and stereo error relative to the first detection (whose own
localization error, a fraction of a pixel, is in every later error of the track). An error above
``outlier_px`` is an outlier; ``sigma_px`` is the robust (1.4826 x MAD) standard deviation per pixel axis of
the inliers: the front end's real measurement noise on these images.
"""

from pathlib import Path

import numpy as np

from slamlens import lie
from slamlens.frontend.stereo_geometry import epipolar_error_px, rays as pixel_rays
from slamlens.io.calibration import read_yaml, stereo_rig
from slamlens.io.stream import Stream
from slamlens.sim.raycast import box_room, camera_pose
from slamlens.sim.render import CameraView

OUTLIER_PX = 3.0


class RenderedGeometry:
    """The room and boxes of a rendered folder's ``render.yaml``, for casting a few rays."""

    def __init__(self, folder):
        record = read_yaml(Path(folder) / "render.yaml")
        summary = record["summary"]
        boxes = summary.get("boxes", [])
        self.room = box_room(*summary["room"], [lo for lo, _ in boxes], [hi for _, hi in boxes])

    def hit_points(self, origin, directions):
        """First surface point along each unit world ray (N, 3) from ``origin``."""
        t, _ = self.room.cast(origin, directions)
        return origin + t[:, None] * directions


def _robust_sigma(residuals):
    if residuals.size == 0:
        return float("nan")
    return float(1.4826 * np.median(np.abs(residuals - np.median(residuals))))


def tracking_statistics(stream_path, rendered_folder=None, outlier_px=OUTLIER_PX):
    """Statistics of a front-end stream; with ``rendered_folder`` (the rendered EuRoC folder it came from) the
    errors against the true projections too. Returns a flat dict."""
    stream = Stream.open(stream_path)
    cams = stream.calibration.cameras
    rig = stereo_rig(*cams)
    stereo_per_frame, obs_per_frame, epipolar = [], [], []
    first_seen, lengths = {}, {}
    errors_left, errors_right, res_left, res_right = [], [], [], []
    truth = stream.groundtruth_states if rendered_folder is not None else None
    geometry = RenderedGeometry(rendered_folder) if rendered_folder is not None else None
    views = [CameraView(c) for c in cams]
    models = [c.camera() for c in cams]
    points = {}
    for frame in stream:
        # A front end's stream: every landmark has a left pixel; the right one where the stereo match held.
        uv_left = frame.uv[:, 0]
        uv_right = frame.uv[:, 1] if frame.uv.shape[1] > 1 else np.full_like(uv_left, np.nan)
        stereo = np.isfinite(uv_left[:, 0]) & np.isfinite(uv_right[:, 0])
        stereo_per_frame.append(int(stereo.sum()))
        obs_per_frame.append(len(frame))
        if stereo.any():
            epipolar.append(epipolar_error_px(rig, pixel_rays(rig.left, uv_left[stereo]),
                                              pixel_rays(rig.right, uv_right[stereo])))  # fmt: skip
        ids = frame.landmark_ids
        for j in ids:
            lengths[int(j)] = lengths.get(int(j), 0) + 1
        if truth is None:
            continue
        k = int(np.searchsorted(truth.t_ns, frame.t_ns))
        if k >= len(truth.t_ns) or truth.t_ns[k] != frame.t_ns:
            raise ValueError(f"{stream_path}: frame {frame.index} (t = {frame.t:.3f} s) has no ground-truth state "
                             "at its time; a rendered folder's frames sit on its ground-truth samples")
        R_WB, p_WB = lie.quat_to_rot(truth.q_wxyz[k]), truth.p[k]
        new = np.array([int(j) not in points for j in ids], bool)
        if new.any():
            R_WC, origin = camera_pose(R_WB, p_WB, cams[0].T_BC)
            rays = models[0].unproject(uv_left[new]) @ R_WC.T
            rays /= np.linalg.norm(rays, axis=1, keepdims=True)
            for j, x in zip(ids[new], geometry.hit_points(origin, rays), strict=True):
                points[int(j)] = x
                first_seen[int(j)] = frame.index
        X = np.array([points[int(j)] for j in ids]).reshape(-1, 3)
        for cam, uv, keep, errs, res in ((0, uv_left, ~new, errors_left, res_left),
                                         (1, uv_right, stereo, errors_right, res_right)):  # fmt: skip
            if not keep.any():
                continue
            p_C = views[cam].points_in_camera(R_WB, p_WB, X[keep])
            proj, valid = models[cam].project(p_C)
            delta = np.where(valid[:, None] & (p_C[:, 2:3] > 0), uv[keep] - proj, np.inf)
            errs.append(np.linalg.norm(delta, axis=1))
            res.append(delta)
    lengths = np.array(list(lengths.values()) or [0])
    epi = np.concatenate(epipolar) if epipolar else np.zeros(0)
    out = {"frames": len(stereo_per_frame), "stereo_matches_mean": float(np.mean(stereo_per_frame)),
           "stereo_matches_min": int(np.min(stereo_per_frame)), "observations_mean": float(np.mean(obs_per_frame)),
           "tracks": int(lengths.size), "track_length_mean": float(lengths.mean()),
           "track_length_median": float(np.median(lengths)), "track_length_p90": float(np.percentile(lengths, 90)),
           "track_length_max": int(lengths.max()), "tracks_ge_10": int((lengths >= 10).sum()),
           "epipolar_px_median": float(np.median(epi)) if epi.size else float("nan"),
           "epipolar_px_sigma": _robust_sigma(epi) if epi.size else float("nan")}  # fmt: skip
    if truth is not None:
        for name, errs, res in (("left", errors_left, res_left), ("right", errors_right, res_right)):
            e = np.concatenate(errs) if errs else np.zeros(0)
            r = np.concatenate(res) if res else np.zeros((0, 2))
            inlier = e <= outlier_px
            out[f"{name}_observations"] = int(e.size)
            out[f"{name}_error_px_median"] = float(np.median(e)) if e.size else float("nan")
            out[f"{name}_error_px_p90"] = float(np.percentile(e[np.isfinite(e)], 90)) if np.isfinite(e).any() else float("nan")
            out[f"{name}_outlier_rate"] = float(1.0 - inlier.mean()) if e.size else float("nan")
            out[f"{name}_sigma_px"] = _robust_sigma(r[inlier].ravel()) if inlier.any() else float("nan")
    return out
