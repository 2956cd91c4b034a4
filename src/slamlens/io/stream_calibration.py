"""The stream's ``calibration.yaml``: the cameras, the IMU noise, gravity and the pixel noise it was made with.

Camera and IMU entries use the EuRoC ``sensor.yaml`` field names (``intrinsics``, ``distortion_coefficients``,
``T_BS``, ``gyroscope_noise_density``, ...), read by the same functions as EuRoC files.
"""

from dataclasses import dataclass, field

import numpy as np
import yaml

from slamlens.io.atomic import atomic_write
from slamlens.io.calibration import (
    yaml_field,
    yaml_floats,
    camera_from_dict,
    camera_to_dict,
    imu_noise_from_dict,
    imu_noise_to_dict,
    read_yaml,
)
from slamlens.io.errors import InputFileError

STANDARD_GRAVITY = 9.81  # DESIGN.md Sec. 3: world gravity along -z, 9.81 m/s^2


@dataclass
class StreamCalibration:
    """``cameras`` (list of CameraCalibration: 1 = mono, 2 = stereo, more for a multi-camera rig; observations
    name their camera by its index here), ``imu`` (ImuNoise), ``gravity`` (3,) in W,
    ``pixel_sigma``: standard deviation of the pixel noise of the observations (px, per axis)."""

    cameras: list
    imu: object
    gravity: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, -STANDARD_GRAVITY]))
    pixel_sigma: float = 1.0

    @property
    def stereo(self):
        return len(self.cameras) >= 2


def read_stream_calibration(path):
    """Read ``calibration.yaml``; missing or malformed fields raise InputFileError naming the field."""
    data = read_yaml(path)
    cams = yaml_field(data, "cameras", path)
    if not isinstance(cams, list) or not cams:
        raise InputFileError(path, "field 'cameras' must be a list of at least one camera")
    cameras = [camera_from_dict(c, path, where=f"cameras[{k}].") for k, c in enumerate(cams)]
    imu = imu_noise_from_dict(yaml_field(data, "imu", path), path, where="imu.", allow_zero=True)
    if "rate_hz" not in data["imu"]:
        raise InputFileError(path, "missing field 'imu.rate_hz'")
    gravity = yaml_floats(yaml_field(data, "gravity", path), "gravity", path, 3)
    sigma = yaml_field(data, "pixel_sigma", path)
    if not isinstance(sigma, (int, float)) or not sigma >= 0:
        raise InputFileError(path, f"field 'pixel_sigma' must be a non-negative number, got {sigma!r}")
    return StreamCalibration(cameras=cameras, imu=imu, gravity=gravity, pixel_sigma=float(sigma))


def write_stream_calibration(path, calibration):
    """Write ``calibration.yaml`` atomically."""
    doc = {
        "cameras": [{"name": f"cam{k}", **camera_to_dict(c)} for k, c in enumerate(calibration.cameras)],
        "imu": imu_noise_to_dict(calibration.imu),
        "gravity": [float(g) for g in calibration.gravity],
        "pixel_sigma": float(calibration.pixel_sigma),
    }
    with atomic_write(path) as f:
        f.write("# slamlens stream calibration: cameras (EuRoC sensor.yaml fields, T_BS = T_BC), IMU noise\n")
        f.write("# densities (continuous time), gravity in the world frame, pixel noise sigma [px].\n")
        yaml.safe_dump(doc, f, sort_keys=False, default_flow_style=None, width=120)
