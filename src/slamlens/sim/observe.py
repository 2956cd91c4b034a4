"""Shared last step of the simulators: render tracked observations frame by frame and write the stream."""

import numpy as np
from tqdm import tqdm

from slamlens import lie
from slamlens.io.imu import ImuSamples
from slamlens.io.stream import StreamWriter


def add_pixel_noise(uv, sigma, rng):
    return uv + rng.normal(scale=sigma, size=uv.shape) if sigma > 0 else uv.copy()


def write_simulated_stream(out, calibration, imu, truth, frame_samples, views, points, tracker, rng, *,
                           outlier_rate=0.0, source="", meta=None, prior=None, progress=True):  # fmt: skip
    """Write a stream: IMU samples, ground truth, and one frame at each IMU sample index in ``frame_samples``.

    ``imu``: ImuSamples (measured); ``truth``: NavStates at the IMU times (the poses the pixels are rendered
    from); ``views``: CameraView per camera (1 = mono, 2 = stereo); ``points`` (M, 3) world landmarks;
    ``tracker``: TrackSimulator choosing which visible points are observed. Pixel noise is
    ``calibration.pixel_sigma``; a fraction ``outlier_rate`` of observations get a uniformly random pixel.
    Returns a dict of counts (frames, observations, outliers, visible per frame) for the stream's meta.
    """
    sigma = calibration.pixel_sigma
    counts = {"observations": 0, "outliers": 0, "visible_per_frame": []}
    with StreamWriter(out, calibration, source=source, meta=meta) as writer:
        writer.add_imu(imu.t_ns, imu.omega, imu.accel)
        for k in tqdm(frame_samples, desc="simulating frames", unit="frame", disable=not progress, leave=False):
            R_WB = lie.quat_to_rot(truth.q_wxyz[k])
            uv0, vis0 = views[0].project(R_WB, truth.p[k], points)
            counts["visible_per_frame"].append(int(vis0.sum()))
            tracks, pts = tracker.step(np.flatnonzero(vis0))
            left = add_pixel_noise(uv0[pts], sigma, rng)
            right = None
            if len(views) > 1:
                uv1, _ = views[1].project(R_WB, truth.p[k], points[pts])
                right = add_pixel_noise(uv1, sigma, rng)
            outlier = rng.random(pts.size) < outlier_rate if outlier_rate > 0 else np.zeros(pts.size, bool)
            if outlier.any():
                size = np.array([calibration.cameras[0].width - 1, calibration.cameras[0].height - 1], float)
                left[outlier] = rng.uniform(size=(int(outlier.sum()), 2)) * size
                if right is not None:
                    seen = outlier & np.isfinite(right[:, 0])
                    right[seen] = rng.uniform(size=(int(seen.sum()), 2)) * size
            writer.add_frame(imu.t_ns[k], tracks, left, right)
            counts["observations"] += pts.size
            counts["outliers"] += int(outlier.sum())
        writer.set_groundtruth(truth)
        if prior is not None:
            writer.set_initial_state(prior)
        track_point = np.asarray(tracker.track_point, dtype=np.int64)
        writer.set_landmarks(np.arange(track_point.size), points[track_point])
        counts["frames"] = len(frame_samples)
        visible = np.asarray(counts.pop("visible_per_frame"))
        counts["visible_per_frame_mean"] = float(visible.mean()) if visible.size else 0.0
        writer.meta["result"] = {k: float(v) if isinstance(v, float) else int(v) for k, v in counts.items()}
    return counts


def imu_samples(t_ns, omega, accel):
    return ImuSamples(np.asarray(t_ns, dtype=np.int64), np.asarray(omega, float), np.asarray(accel, float))
