"""Running a front end over a EuRoC ASL folder and writing the measurement stream (DESIGN.md Sec. 4).

Every pair the front end cannot use is skipped with a message saying which and why: a cam0/cam1 timestamp
without a partner, a missing or undecodable PNG, a wrong image size, a blank image, or a frame with too few
stereo features. The list is kept in the stream's ``meta.skipped`` and in :attr:`FrontendRun.skipped`.
"""

import csv
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from slamlens.frontend.brisk_tracker import BriskTracker
from slamlens.frontend.frame_stats import LOW_FEATURE_COUNT, STATS_FIELDS, low_feature_stretches, summarize
from slamlens.frontend.images import FrameSkipped, load_stereo_pair
from slamlens.frontend.klt_tracker import KltTracker
from slamlens.frontend.settings import TRACKERS, FrontendSettings
from slamlens.io.atomic import atomic_write
from slamlens.io.calibration import stereo_rig

STATS_FILE = "frontend_stats.csv"


@dataclass
class FrontendRun:
    """What a run produced: the stream folder, per-frame statistics, skipped frames ``(t_ns, reason)``, the
    length (frames seen) of every landmark track, the summary of :func:`frame_stats.summarize`, the front end's
    left-camera poses ``T_WC0`` per written frame (visual odometry when no prediction was given) and its
    :class:`LandmarkMap` (frame indices are the stream's)."""

    stream_path: Path
    tracker: str
    stats: list
    skipped: list = field(default_factory=list)
    track_lengths: np.ndarray = field(default_factory=lambda: np.empty(0, dtype=int))
    summary: dict = field(default_factory=dict)
    poses: list = field(default_factory=list)
    landmarks: object = None


def make_tracker(name, rig, settings):
    if name not in TRACKERS:
        raise ValueError(f"unknown tracker {name!r} (expected one of {', '.join(TRACKERS)})")
    return {"brisk": BriskTracker, "klt": KltTracker}[name](rig, settings)


def run_frontend(euroc_dir, out_dir, tracker="brisk", settings=None, max_frames=None, groundtruth=None,
                 predict=None, progress=False, log=None, meta=None):  # fmt: skip
    """Run ``tracker`` ('brisk' or 'klt') over the stereo pairs of ``euroc_dir`` and write the stream to ``out_dir``.

    ``euroc_dir``: an ASL folder (EuRoC, TUM-VI), or a :class:`slamlens.datasets.inputs.SequenceInput` (also ROS
    bags).
    ``max_frames``: use only the first N stereo pairs. ``groundtruth``: TUM / ASL states file copied into the
    stream (else the folder's own, if any). ``predict(t_ns) -> T_WB (4x4) or None``: the estimator's predicted
    body pose for the motion check (None: PnP RANSAC). ``log(message)`` receives the skip messages. ``meta``:
    extra entries for the stream's ``meta`` (the cache key).
    """
    from tqdm import tqdm

    from slamlens.datasets.inputs import SequenceInput
    from slamlens.io.stream import StreamWriter

    settings = settings or FrontendSettings()
    log = log or (lambda message: None)
    source = SequenceInput.of(euroc_dir, groundtruth=groundtruth)
    sequence = source.read()
    rig = stereo_rig(*sequence.cameras)
    frontend = make_tracker(tracker, rig, settings)
    skipped = []

    def skip(t_ns, reason, what="frame"):
        skipped.append((int(t_ns), reason))
        log(f"skipping {what} t={t_ns}: {reason}")

    for camera, t_ns, reason in sequence.images.unpaired:
        skip(t_ns, f"{camera}: {reason}", what=f"{camera} image")
    images = sequence.images
    count = len(images) if max_frames is None else min(len(images), int(max_frames))
    calibration = sequence.stream_calibration(pixel_sigma=settings.pixel_sigma)
    stats, poses = [], []
    out_dir = Path(out_dir)
    with StreamWriter(out_dir, calibration, source=f"slamlens frontend --tracker {tracker} {sequence.root}") as w:
        for k in tqdm(range(count), desc=f"frontend {tracker}", unit="frame", disable=not progress):
            t_ns = int(images.t_ns[k])
            try:
                left, right = load_stereo_pair(images.left[k], images.right[k], rig, settings.min_image_std)
                obs = frontend.process(t_ns, left, right, predict(t_ns) if predict else None)
            except FrameSkipped as exc:
                skip(t_ns, str(exc))
                continue
            w.add_frame(t_ns, obs.landmark_ids, obs.uv_left, obs.uv_right)
            stats.append(obs.stats)
            poses.append(obs.T_WC0)
        if not stats:
            raise ValueError(f"{sequence.root}: no usable stereo frame among {count} (see the skip messages)")
        last_ns = stats[-1].t_ns
        imu = sequence.imu.between(np.iinfo(np.int64).min, last_ns)
        if len(imu) == 0 or imu.t_ns[0] > stats[0].t_ns:
            log(f"warning: the IMU starts after the first frame ({sequence.imu_source})")
        w.add_imu(imu.t_ns, imu.omega, imu.accel)
        if sequence.groundtruth is not None:
            w.set_groundtruth(sequence.groundtruth)
        weak = low_feature_stretches(stats, stats[0].t_ns)
        for stretch in weak:
            log(f"warning: {stretch['frames']} frames from t = {stretch['start_s']:.2f} s to {stretch['end_s']:.2f} s "
                f"have fewer than {LOW_FEATURE_COUNT} features (min {stretch['min_features']})")
        w.meta.update({"tracker": tracker, "frames_used": len(stats), "frames_listed": count,
                       "low_feature_stretches": weak,
                       "skipped": [{"t_ns": t, "reason": r} for t, r in skipped], "settings": asdict(settings),
                       **(meta or {})})  # fmt: skip
    lengths = frontend.map.track_lengths()
    write_stats_csv(out_dir / STATS_FILE, stats)
    return FrontendRun(stream_path=out_dir, tracker=tracker, stats=stats, skipped=skipped, track_lengths=lengths,
                       summary=summarize(stats, lengths), poses=poses, landmarks=frontend.map)  # fmt: skip


def write_stats_csv(path, stats):
    """Per-frame statistics beside the stream (``frontend_stats.csv``), for later inspection."""
    names = STATS_FIELDS + ["epipolar_inlier_ratio", "survival"]
    with atomic_write(path, newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["#" + names[0], *names[1:]])
        for s in stats:
            row = s.row()
            writer.writerow([row[n] for n in names])
