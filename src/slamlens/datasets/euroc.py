"""EuRoC ASL folders: ``mav0/{cam0,cam1}/data.csv`` + PNGs, ``imu0/data.csv``, ``sensor.yaml`` files, and ground
truth from ``state_groundtruth_estimate0/data.csv`` or a separate TUM / ASL-states file. TUM-VI's folders have the
same layout, their calibration in Kalibr files (``dso/``) and their ground truth in ``mocap0/data.csv``.

The shared ``V1_01_easy_head`` folder is what real data often is: cam1's list has four rows more than cam0's
(images not shipped), the IMU runs for the whole 145.6 s sequence, and the ground truth (a separate file) starts
about 1 s after the first image. The reader pairs left/right images by timestamp and reports every row it
could not pair, or whose PNG is missing, in :attr:`StereoImages.unpaired` instead of failing or hiding it.
"""

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from slamlens.datasets.rig_calibration import folder_rig
from slamlens.io.csv_table import columns, read_table, time_table_spec
from slamlens.io.errors import InputFileError
from slamlens.io.imu import read_imu_csv
from slamlens.io.states import read_groundtruth, read_states_csv
from slamlens.io.stream_calibration import StreamCalibration

IMAGE_LIST_SPEC = time_table_spec(columns("t_ns:int,filename:str"), external=True)


@dataclass
class ImageList:
    """One camera's ``data.csv``: ``t_ns`` (N,) and the PNG paths."""

    t_ns: np.ndarray
    paths: list


@dataclass
class StereoImages:
    """Left/right image pairs with equal timestamps (within ``tolerance_ns``).

    ``unpaired``: (camera, t_ns, reason) for every listed image left out: no partner in the other camera, or
    its PNG file missing.
    """

    t_ns: np.ndarray
    left: list
    right: list
    unpaired: list = field(default_factory=list)

    def __len__(self):
        return self.t_ns.size


@dataclass
class EurocSequence:
    """A loaded EuRoC sequence (``root`` is the ``mav0`` folder)."""

    root: Path
    cameras: list  # CameraCalibration for cam0, cam1
    imu_noise: object  # ImuNoise
    imu: object  # ImuSamples
    images: StereoImages
    groundtruth: object = None  # NavStates or None
    groundtruth_path: Path = None

    @property
    def name(self):
        return self.root.parent.name

    @property
    def imu_source(self):
        """Where the IMU samples were read (named in warnings)."""
        return self.root / "imu0" / "data.csv"

    def stream_calibration(self, pixel_sigma=1.0, mono=False):
        """The calibration a stream made from this sequence carries (cam0 only with ``mono``)."""
        return StreamCalibration(cameras=self.cameras[:1] if mono else list(self.cameras), imu=self.imu_noise,
                                 pixel_sigma=pixel_sigma)  # fmt: skip


def mav0_folder(path):
    """The ``mav0`` folder of a sequence given as the sequence folder or ``mav0`` itself."""
    path = Path(path)
    if (path / "mav0").is_dir():
        path = path / "mav0"
    if not (path / "imu0").is_dir() or not (path / "cam0").is_dir():
        raise InputFileError(path, "not an EuRoC ASL folder (expected mav0/cam0 and mav0/imu0)")
    return path


def is_euroc_folder(path):
    try:
        mav0_folder(path)
    except InputFileError:
        return False
    return True


def read_image_list(camera_dir):
    """Read ``camX/data.csv``: timestamps and PNG paths under ``camX/data/``."""
    camera_dir = Path(camera_dir)
    table = read_table(camera_dir / "data.csv", IMAGE_LIST_SPEC)
    return ImageList(t_ns=table["t_ns"], paths=[camera_dir / "data" / str(name) for name in table["filename"]])


def pair_stereo(left, right, tolerance_ns=0, check_files=True):
    """Pair two image lists by nearest timestamp within ``tolerance_ns`` (EuRoC cameras are synchronized, so
    timestamps are equal); a pair is kept only when both PNGs exist (``check_files``)."""
    unpaired = []
    n = right.t_ns.size
    if n:
        hi = np.clip(np.searchsorted(right.t_ns, left.t_ns), 0, n - 1)
        lo = np.clip(hi - 1, 0, n - 1)
        j = np.where(np.abs(right.t_ns[lo] - left.t_ns) < np.abs(right.t_ns[hi] - left.t_ns), lo, hi)
        matched = np.abs(right.t_ns[j] - left.t_ns) <= tolerance_ns
    else:
        j = np.zeros(left.t_ns.size, dtype=int)
        matched = np.zeros(left.t_ns.size, dtype=bool)
    used = np.zeros(right.t_ns.size, dtype=bool)
    t, lefts, rights = [], [], []
    for i in range(left.t_ns.size):
        if not matched[i] or used[j[i]]:
            unpaired.append(("cam0", int(left.t_ns[i]), "no cam1 image at this time"))
            continue
        used[j[i]] = True
        missing = [p for p in (left.paths[i], right.paths[j[i]]) if check_files and not p.is_file()]
        if missing:
            unpaired.append(("cam0", int(left.t_ns[i]), f"missing file {missing[0]}"))
            continue
        t.append(int(left.t_ns[i]))
        lefts.append(left.paths[i])
        rights.append(right.paths[j[i]])
    for k in np.flatnonzero(~used):
        unpaired.append(("cam1", int(right.t_ns[k]), "no cam0 image at this time"))
    return StereoImages(t_ns=np.asarray(t, dtype=np.int64), left=lefts, right=rights, unpaired=unpaired)


def read_euroc(path, groundtruth=None, tolerance_ns=0):
    """Load a EuRoC sequence.

    ``groundtruth``: a TUM file or ASL states CSV (e.g. ``shared/data/euroc/groundtruth/V1_01_easy.txt``); when
    None, ``mav0/state_groundtruth_estimate0/data.csv`` (EuRoC) or ``mav0/mocap0/data.csv`` (TUM-VI's poses) is
    used if present, else there is no ground truth. The calibration is :func:`rig_calibration.folder_rig`'s.
    """
    root = mav0_folder(path)
    rig = folder_rig(root)
    cameras, imu_noise = rig.cameras, rig.imu_noise
    imu = read_imu_csv(root / "imu0" / "data.csv", euroc=True)
    images = pair_stereo(read_image_list(root / "cam0"), read_image_list(root / "cam1"), tolerance_ns)
    gt_path, states = None, None
    if groundtruth is not None:
        gt_path = Path(groundtruth)
        states = read_groundtruth(gt_path)
    elif (root / "state_groundtruth_estimate0" / "data.csv").is_file():
        gt_path = root / "state_groundtruth_estimate0" / "data.csv"
        states = read_states_csv(gt_path, asl=True)
    elif (root / "mocap0" / "data.csv").is_file():
        gt_path = root / "mocap0" / "data.csv"
        states = read_groundtruth(gt_path)
    return EurocSequence(root=root, cameras=cameras, imu_noise=imu_noise, imu=imu, images=images,
                         groundtruth=states, groundtruth_path=gt_path)  # fmt: skip
