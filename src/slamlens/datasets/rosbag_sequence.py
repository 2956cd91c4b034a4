"""A ROS bag as a stereo-inertial sequence: the same :class:`EurocSequence` the ASL folder reader gives, its
images decoded from the bag as the front end reads them (:mod:`slamlens.io.rosbag`).

Topics: ``--topics`` first, then those the Kalibr calibration names (``rostopic``), then EuRoC's names. The
calibration is never in a bag: ``--calibration`` (an ASL folder or a Kalibr camchain) is required. Ground truth:
``--groundtruth`` first, else the bag's Vicon pose topic.
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slamlens.datasets.euroc import EurocSequence, ImageList, pair_stereo
from slamlens.datasets.rig_calibration import read_rig_calibration
from slamlens.io.errors import InputFileError
from slamlens.io.rosbag import EUROC_TOPICS, BagImage, BagImageCursor, RosBag
from slamlens.io.states import read_groundtruth


@dataclass
class BagSequence(EurocSequence):
    """A sequence read from a bag (``root`` is the bag file or folder); ``topics`` are those used."""

    topics: dict = None
    bag: RosBag = None

    @property
    def name(self):
        return self.root.stem if self.root.is_file() else self.root.name

    @property
    def imu_source(self):
        return f"{self.root} topic {self.topics['imu']}"


def resolve_topics(given, calibration_topics):
    return {**EUROC_TOPICS, **(calibration_topics or {}), **(given or {})}


def _check_synchronized(path, topics, left, right, images):
    """A stereo pair that never shares a stamp is a setup error, named as such (not a list of skipped frames)."""
    if len(images) > 0:
        return
    n = min(left.size, right.size)
    offset = float(np.median(right[:n] - left[:n])) * 1e-6 if n else float("nan")
    raise InputFileError(path, f"stereo topics {topics['cam0']} ({left.size} images) and {topics['cam1']} "
                               f"({right.size} images) have no image at the same header stamp (median offset "
                               f"{offset:.3f} ms): the stereo pair is not synchronized")  # fmt: skip


def read_rosbag(path, calibration=None, imu_calibration=None, topics=None, groundtruth=None, tolerance_ns=0):
    """Open a bag as a sequence. ``topics``: {'cam0', 'cam1', 'imu', 'groundtruth': topic} overrides."""
    path = Path(path)
    if calibration is None:
        raise InputFileError(path, "a ROS bag carries no calibration: give --calibration (an EuRoC / TUM-VI ASL "
                                   "folder, or a Kalibr camchain yaml with --imu-calibration)")  # fmt: skip
    rig = read_rig_calibration(calibration, imu_calibration)
    used = resolve_topics(topics, rig.topics)
    bag = RosBag(path)
    imu = bag.read_imu(used["imu"])
    left_t = bag.image_stamps(used["cam0"], "cam0")
    right_t = bag.image_stamps(used["cam1"], "cam1")
    cursor = BagImageCursor(bag, (used["cam0"], used["cam1"]))
    lists = [ImageList(t_ns=np.sort(t), paths=[BagImage(cursor, used[cam], int(s)) for s in np.sort(t)])
             for cam, t in (("cam0", left_t), ("cam1", right_t))]  # fmt: skip
    images = pair_stereo(*lists, tolerance_ns=tolerance_ns, check_files=False)
    _check_synchronized(path, used, lists[0].t_ns, lists[1].t_ns, images)
    gt_path, states = None, None
    if groundtruth is not None:
        gt_path, states = Path(groundtruth), read_groundtruth(groundtruth)
    else:
        gt_topic = (topics or {}).get("groundtruth") or bag.groundtruth_topic()
        if gt_topic is not None:
            used["groundtruth"] = gt_topic
            states = bag.read_poses(gt_topic)
    return BagSequence(root=path, cameras=rig.cameras, imu_noise=rig.imu_noise, imu=imu, images=images,
                       groundtruth=states, groundtruth_path=gt_path, topics=used, bag=bag)  # fmt: skip
