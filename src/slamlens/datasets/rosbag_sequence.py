"""A ROS bag as a stereo-inertial sequence: the same :class:`EurocSequence` the ASL folder reader gives, its
images decoded from the bag as the front end reads them (:mod:`slamlens.io.rosbag`).

Topics: ``--topics`` first, then those the Kalibr calibration names (``rostopic``), then EuRoC's names. The
calibration is never in a bag: ``--calibration`` (an ASL folder or a Kalibr camchain) is required. Ground truth:
``--groundtruth`` first, else the bag's Vicon pose topic.
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slamlens.datasets.euroc import EurocSequence, ImageList, is_euroc_folder, mav0_folder, pair_stereo
from slamlens.datasets.rig_calibration import folder_rig, kalibr_rig
from slamlens.io.calibration import read_euroc_imu_yaml, read_yaml
from slamlens.io.errors import InputFileError
from slamlens.io.kalibr import is_kalibr_camchain, read_kalibr_imu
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


def bag_rig(path, imu_calibration=None):
    """``--calibration PATH`` (with ``--imu-calibration``): an ASL folder (EuRoC or TUM-VI) or a Kalibr camchain."""
    path = Path(path)
    if path.is_dir():
        if not is_euroc_folder(path):
            raise InputFileError(path, "--calibration: not an ASL folder (expected mav0/cam0 and mav0/imu0)")
        rig = folder_rig(mav0_folder(path))
        if imu_calibration is not None:
            rig.imu_noise = _imu_file(imu_calibration)
        return rig
    if not path.is_file():
        raise InputFileError(path, "--calibration: no such file or folder")
    if not is_kalibr_camchain(path):
        raise InputFileError(path, "--calibration: neither an ASL folder nor a Kalibr camchain yaml (cam0: "
                                   "T_cam_imu, intrinsics, distortion_coeffs, ...)")  # fmt: skip
    return kalibr_rig(path, imu_calibration)


def _imu_file(path):
    """An IMU noise file: Kalibr's IMU yaml (``imu0:`` entry) or EuRoC's ``imu0/sensor.yaml``."""
    return read_kalibr_imu(path)[0] if "imu0" in read_yaml(path) else read_euroc_imu_yaml(path)


def read_rosbag(path, calibration=None, imu_calibration=None, topics=None, groundtruth=None, tolerance_ns=0):
    """Open a bag as a sequence. ``topics``: {'cam0', 'cam1', 'imu', 'groundtruth': topic} overrides."""
    path = Path(path)
    if calibration is None:
        raise InputFileError(path, "a ROS bag carries no calibration: give --calibration (an EuRoC / TUM-VI ASL "
                                   "folder, or a Kalibr camchain yaml with --imu-calibration)")  # fmt: skip
    rig = bag_rig(calibration, imu_calibration)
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
