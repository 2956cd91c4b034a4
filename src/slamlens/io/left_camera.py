"""A monocular copy of a stereo measurement stream: the left camera's observations only, up to an end time.

P2 ran monocular VIO; on a stereo front end's stream (rendered or real images) this is the mono input that the same
tracks give: every landmark keeps its left-camera pixels, the right camera and its pixels are dropped. IMU, ground
truth and a prior are copied (those after ``end_ns`` left out), so every estimator on the copy starts the way it
would on a mono recording (no stereo odometry: static initialization judged by the IMU).
"""

from dataclasses import replace

import numpy as np

from slamlens.io.stream import Stream, StreamWriter


def write_left_camera_copy(source, out, end_ns=None):
    """Write the left-camera copy of stream ``source`` into ``out``, the frames and IMU samples after ``end_ns``
    (absolute ns, None = keep all) left out; returns its counts."""
    stream = Stream.open(source)
    if stream.num_cameras < 2:
        raise ValueError(f"{stream.path}: a left-camera copy needs a stereo stream, this one has "
                         f"{stream.num_cameras} camera")  # fmt: skip
    end = np.iinfo(np.int64).max if end_ns is None else int(end_ns)
    if len(stream) and int(stream.frame_times_ns[0]) > end:
        raise ValueError(f"{stream.path}: the end time {end} ns is before the first frame ({stream.frame_times_ns[0]})")
    calibration = replace(stream.calibration, cameras=stream.calibration.cameras[:1])
    meta = {**stream.meta, "left_camera_of": str(stream.path), "end_ns": end_ns}
    dropped = 0
    with StreamWriter(out, calibration, source=f"left camera of: {stream.source}", meta=meta) as writer:
        imu = stream.imu.slice(0, int(np.searchsorted(stream.imu.t_ns, end, side="right")))
        writer.add_imu(imu.t_ns, imu.omega, imu.accel)
        for frame in stream:
            if frame.t_ns > end:
                break
            left = frame.seen[:, 0]
            dropped += int((~left).sum())
            writer.add_frame(frame.t_ns, frame.landmark_ids[left], frame.uv[left, 0])
        truth = stream.groundtruth_states
        if truth is None and stream.run_groundtruth is not None:
            truth = stream.run_groundtruth  # poses or positions only
        if truth is not None:
            writer.set_groundtruth(truth.select(truth.t_ns <= end))
        if stream.initial_state is not None:
            writer.set_initial_state(stream.initial_state)
    return {"frames": writer.num_frames, "imu_samples": writer.num_imu, "observations": writer.num_observations,
            "right_only_dropped": dropped}  # fmt: skip
