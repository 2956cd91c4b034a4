"""Stereo visual odometry over the first frames of a stream: the metric body poses that initialization in motion
aligns with the IMU (:mod:`slamlens.frontend.visual_inertial_alignment`).

Frame to map: the first frame's stereo matches are triangulated in its left camera frame ``V`` (the odometry's
world); every later frame's pose is PnP RANSAC (:func:`slamlens.frontend.motion_check.pnp_ransac`, refined on
its inliers) on the landmarks triangulated so far, and its new stereo matches join the map. Stereo makes the
poses metric, so no scale is estimated. It reads the stream's observations only -- never its ground truth.
"""

from dataclasses import dataclass

import numpy as np

from slamlens.frontend.motion_check import pnp_ransac
from slamlens.frontend.settings import FrontendSettings
from slamlens.frontend.stereo_geometry import triangulate_matches
from slamlens.io.calibration import stereo_rig


@dataclass
class OdometryWindow:
    """Body poses ``T_VB`` (K, 4, 4) at frames ``0..K-1`` (times ``t_ns``), in the first left camera frame V;
    ``inliers`` (K,) the landmarks each pose rests on (the first frame: its triangulated stereo matches)."""

    t_ns: np.ndarray
    T_VB: np.ndarray
    inliers: np.ndarray

    @property
    def seconds(self):
        return (int(self.t_ns[-1]) - int(self.t_ns[0])) * 1e-9

    def max_displacement(self):
        """Largest distance of the body from where it was at the first frame (m)."""
        return float(np.linalg.norm(self.T_VB[:, :3, 3] - self.T_VB[0, :3, 3], axis=1).max())


def stereo_odometry(stream, window_s, settings=FrontendSettings()):
    """The odometry window of the frames within ``window_s`` seconds of the stream's first frame.

    Raises ValueError naming the frame and the reason when the stream is not stereo or the odometry cannot
    follow (too few stereo landmarks, or too few of them seen again for PnP)."""
    if not stream.calibration.stereo:
        raise ValueError("stereo odometry needs a stereo stream (this one has one camera)")
    if not len(stream):
        raise ValueError("the stream has no frames")
    rig = stereo_rig(*stream.calibration.cameras[:2])
    T_CB = np.linalg.inv(rig.T_BC_left)
    end_ns = int(stream.frame_times_ns[0]) + int(round(window_s * 1e9))
    points = {}  # landmark id -> point in V
    times, poses, inliers = [], [], []
    for frame in stream.frames():
        if frame.t_ns > end_ns:
            break
        where = f"frame {frame.index} (t = {frame.t:.2f} s)"
        ids = frame.landmark_ids
        known = np.array([int(i) in points for i in ids], dtype=bool) & frame.seen[:, 0]
        if frame.index == 0:
            T_VC, support = np.eye(4), 0
        else:
            mapped = np.array([points[int(i)] for i in ids[known]]).reshape(-1, 3)
            T_VC, mask = pnp_ransac(rig, mapped, frame.uv[known, 0], settings)
            if T_VC is None:
                raise ValueError(f"stereo odometry lost at {where}: {int(known.sum())} landmarks seen again, no "
                                 f"pose with {settings.min_pnp_points} consistent ones")  # fmt: skip
            support = int(mask.sum())
        new = frame.seen[:, 0] & frame.seen[:, 1] & ~known
        p_C, ok = triangulate_matches(rig, frame.uv[new, 0], frame.uv[new, 1], settings.min_depth_m,
                                      settings.max_depth_m)  # fmt: skip
        for i, p in zip(ids[new][ok], p_C[ok] @ T_VC[:3, :3].T + T_VC[:3, 3]):
            points[int(i)] = p
        if frame.index == 0:
            support = int(ok.sum())
            if support < settings.min_pnp_points:
                raise ValueError(f"stereo odometry cannot start at {where}: {support} stereo landmarks "
                                 f"triangulated, at least {settings.min_pnp_points} needed")  # fmt: skip
        times.append(frame.t_ns)
        poses.append(T_VC @ T_CB)
        inliers.append(support)
    if len(times) < 3:
        raise ValueError(f"only {len(times)} frames within {window_s} s of the first frame")
    return OdometryWindow(np.asarray(times, dtype=np.int64), np.asarray(poses), np.asarray(inliers))
