"""Where a stereo-inertial rig's calibration comes from: an ASL folder's own files, or Kalibr's.

- EuRoC: ``mav0/cam0/sensor.yaml``, ``mav0/cam1/sensor.yaml``, ``mav0/imu0/sensor.yaml``;
- TUM-VI: Kalibr files beside ``mav0``: ``dso/camchain.yaml`` and ``dso/imu_config.yaml``;
- a Kalibr ``camchain`` yaml given directly (its IMU noise from Kalibr's IMU yaml).

A bag's ``--calibration PATH`` is resolved to one of these by :func:`slamlens.datasets.rosbag_sequence.bag_rig`.
"""

from dataclasses import dataclass, field
from pathlib import Path

from slamlens.io.calibration import read_euroc_camera_yaml, read_euroc_imu_yaml
from slamlens.io.errors import InputFileError
from slamlens.io.kalibr import read_kalibr_camchain, read_kalibr_imu

TUMVI_CAMCHAIN = Path("dso") / "camchain.yaml"
TUMVI_IMU = Path("dso") / "imu_config.yaml"


@dataclass
class RigCalibration:
    """cam0, cam1 (CameraCalibration), the IMU noise, the files they came from, and the topics a Kalibr file
    names ({'cam0': ..., 'cam1': ..., 'imu': ...}, for bags)."""

    cameras: list
    imu_noise: object
    files: list
    topics: dict = field(default_factory=dict)


def _stereo(cameras, path):
    if len(cameras) < 2:
        raise InputFileError(path, f"holds {len(cameras)} camera(s); the front end needs a stereo pair (cam0, cam1)")
    return cameras[:2]


def kalibr_rig(camchain, imu_yaml):
    """A rig from Kalibr's camchain and IMU yaml files."""
    chain = read_kalibr_camchain(camchain)
    if imu_yaml is None:
        raise InputFileError(camchain, "a Kalibr camchain holds no IMU noise: give --imu-calibration (Kalibr's IMU "
                                       "yaml, imu0: accelerometer_noise_density, ...)")  # fmt: skip
    noise, imu_topic = read_kalibr_imu(imu_yaml)
    topics = {name: t for name, t in zip(("cam0", "cam1"), chain.topics) if t}
    if imu_topic:
        topics["imu"] = imu_topic
    return RigCalibration(cameras=_stereo(chain.cameras, camchain), imu_noise=noise,
                          files=[Path(camchain), Path(imu_yaml)], topics=topics)  # fmt: skip


def folder_rig(mav0):
    """The calibration an ASL folder carries (EuRoC's sensor.yaml files, else TUM-VI's ``dso/`` Kalibr files)."""
    mav0 = Path(mav0)
    if (mav0 / "cam0" / "sensor.yaml").is_file() or not (mav0.parent / TUMVI_CAMCHAIN).is_file():
        files = [mav0 / cam / "sensor.yaml" for cam in ("cam0", "cam1", "imu0")]
        missing = [f for f in files if not f.is_file()]
        if missing:
            raise InputFileError(missing[0], f"calibration file missing (expected EuRoC's mav0/*/sensor.yaml, or "
                                             f"TUM-VI's {TUMVI_CAMCHAIN} beside mav0)")  # fmt: skip
        cameras = [read_euroc_camera_yaml(f) for f in files[:2]]
        return RigCalibration(cameras=cameras, imu_noise=read_euroc_imu_yaml(files[2]), files=files)
    imu = mav0.parent / TUMVI_IMU
    return kalibr_rig(mav0.parent / TUMVI_CAMCHAIN, imu if imu.is_file() else None)
