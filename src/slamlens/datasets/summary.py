"""Summaries of a stream directory or a EuRoC folder (what ``slamlens info`` prints), as plain dicts."""

import numpy as np

from slamlens.io.states import seconds_to_ns
from slamlens.io.stream import Stream


def _rate(t_ns):
    return round(1e9 / float(np.median(np.diff(t_ns))), 3) if len(t_ns) > 1 else 0.0


def _span(t_ns, t0_ns):
    if len(t_ns) == 0:
        return None
    return {"start_s": round((int(t_ns[0]) - t0_ns) * 1e-9, 6), "end_s": round((int(t_ns[-1]) - t0_ns) * 1e-9, 6)}


def _stats(values):
    values = np.asarray(values, dtype=float)
    if values.size == 0:
        return None
    return {"mean": round(float(values.mean()), 3), "median": float(np.median(values)),
            "min": float(values.min()), "max": float(values.max())}  # fmt: skip


def calibration_summary(cameras, imu_noise, gravity=None, pixel_sigma=None):
    cams = []
    for k, c in enumerate(cameras):
        entry = {"name": f"cam{k}", "resolution": [c.width, c.height], "rate_hz": c.rate_hz,
                 "intrinsics": [float(x) for x in c.intrinsics], "distortion_model": c.distortion_model,
                 "distortion": [float(x) for x in c.distortion],
                 "p_BC": [round(float(x), 6) for x in c.T_BC[:3, 3]]}  # fmt: skip
        cams.append(entry)
    out = {"cameras": cams}
    if len(cameras) == 2:
        out["stereo_baseline_m"] = round(float(np.linalg.norm(cameras[1].T_BC[:3, 3] - cameras[0].T_BC[:3, 3])), 6)
    out["imu"] = {k: float(v) for k, v in imu_noise.as_dict().items()}
    if gravity is not None:
        out["gravity"] = [float(g) for g in gravity]
    if pixel_sigma is not None:
        out["pixel_sigma"] = pixel_sigma
    return out


def groundtruth_coverage(gt_t_ns, sensor_t_ns, t0_ns):
    """How much of the sensor time span the ground truth covers (fraction of frames inside its span)."""
    if gt_t_ns is None or len(gt_t_ns) == 0:
        return None
    inside = (sensor_t_ns >= gt_t_ns[0]) & (sensor_t_ns <= gt_t_ns[-1])
    return {"samples": int(len(gt_t_ns)), "rate_hz": _rate(gt_t_ns), **_span(gt_t_ns, t0_ns),
            "frames_covered": float(round(inside.mean(), 6)) if len(sensor_t_ns) else 0.0}  # fmt: skip


def summarize_stream(path):
    stream = Stream.open(path)
    per_frame, stereo, ids = [], [], []
    for frame in stream:
        per_frame.append(len(frame))
        stereo.append(int(frame.seen[:, :2].all(axis=1).sum()) if frame.uv.shape[1] > 1 else 0)
        ids.append(frame.landmark_ids)
    # Track length = observations per landmark id (P2's "average feature track length").
    track_lengths = np.unique(np.concatenate(ids), return_counts=True)[1] if ids else np.empty(0)
    t0 = stream.t0_ns
    cal = stream.calibration
    gt = stream.groundtruth_states
    gt_t = gt.t_ns if gt is not None else None
    if gt_t is None and stream.groundtruth is not None:
        gt_t = seconds_to_ns(stream.groundtruth.t, t0)
    ends = [t for t in (stream.imu.t_ns[-1:], stream.frame_times_ns[-1:]) if len(t)]
    duration = (max(int(t[0]) for t in ends) - t0) * 1e-9 if ends else 0.0
    return {
        "kind": "stream",
        "path": str(stream.path),
        "source": stream.source,
        "frames": len(stream),
        "imu_samples": len(stream.imu),
        "observations": int(sum(per_frame)),
        "duration_s": round(duration, 6),
        "frame_rate_hz": _rate(stream.frame_times_ns),
        "imu_rate_hz": _rate(stream.imu.t_ns),
        "frames_span": _span(stream.frame_times_ns, t0),
        "imu_span": _span(stream.imu.t_ns, t0),
        "landmarks_per_frame": _stats(per_frame),
        "stereo_observations_per_frame": _stats(stereo) if cal.stereo else None,
        "landmarks": int(track_lengths.size),
        "track_length": _stats(track_lengths),
        "calibration": calibration_summary(cal.cameras, cal.imu, cal.gravity, cal.pixel_sigma),
        "groundtruth": groundtruth_coverage(gt_t, stream.frame_times_ns, t0),
        "groundtruth_states": gt is not None,
        "initial_state": stream.initial_state is not None,
        "meta": stream.meta,
    }


def summarize_euroc(path, groundtruth=None):
    from slamlens.datasets.euroc import read_euroc

    return summarize_sequence(read_euroc(path, groundtruth=groundtruth), "euroc")


def summarize_bag(source):
    """A ROS bag (a :class:`slamlens.datasets.inputs.SequenceInput`): its topics, and the sequence they make."""
    from slamlens.io.rosbag import RosBag

    if source.calibration is None:
        with RosBag(source.path) as bag:
            topics = {t.topic: {"type": t.msgtype, "messages": t.count} for t in bag.topics().values()}
        return {"kind": "rosbag", "path": str(source.path), "topics": topics,
                "note": "a bag carries no calibration: give --calibration to summarize its stereo frames"}  # fmt: skip
    sequence = source.read()
    topics = {t.topic: {"type": t.msgtype, "messages": t.count} for t in sequence.bag.topics().values()}
    return {**summarize_sequence(sequence, "rosbag"), "topics_used": sequence.topics, "topics": topics}


def summarize_sequence(seq, kind):
    t0 = int(min(seq.imu.t_ns[0], seq.images.t_ns[0])) if len(seq.images) else int(seq.imu.t_ns[0])
    return {
        "kind": kind,
        "path": str(seq.root),
        "stereo_frames": len(seq.images),
        "unpaired_images": [{"camera": c, "t_ns": t, "reason": r} for c, t, r in seq.images.unpaired],
        "imu_samples": len(seq.imu),
        "duration_s": round((int(max(seq.imu.t_ns[-1], seq.images.t_ns[-1] if len(seq.images) else 0)) - t0) * 1e-9, 6),
        "frame_rate_hz": _rate(seq.images.t_ns),
        "imu_rate_hz": _rate(seq.imu.t_ns),
        "frames_span": _span(seq.images.t_ns, t0),
        "imu_span": _span(seq.imu.t_ns, t0),
        "calibration": calibration_summary(seq.cameras, seq.imu_noise),
        "groundtruth": groundtruth_coverage(None if seq.groundtruth is None else seq.groundtruth.t_ns,
                                            seq.images.t_ns, t0),  # fmt: skip
        "groundtruth_file": None if seq.groundtruth_path is None else str(seq.groundtruth_path),
        "groundtruth_has_velocity": bool(seq.groundtruth is not None and seq.groundtruth.has_velocity),
    }
