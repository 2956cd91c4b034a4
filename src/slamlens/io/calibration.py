"""Sensor calibration: cameras (intrinsics, distortion, T_BC), IMU noise, and the EuRoC ``sensor.yaml`` reader."""

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from slamlens.io.errors import InputFileError


@dataclass
class CameraCalibration:
    """One camera: pinhole intrinsics (fx, fy, cx, cy), distortion, resolution and T_BC (camera to body)."""

    intrinsics: np.ndarray
    distortion_model: str
    distortion: np.ndarray
    width: int
    height: int
    T_BC: np.ndarray = field(default_factory=lambda: np.eye(4))
    rate_hz: float = 0.0

    def camera(self):
        """The C++ camera model of this calibration."""
        from slamlens.models import Camera

        return Camera(self.intrinsics, self.distortion_model, self.distortion, self.width, self.height)


@dataclass
class ImuNoise:
    """Continuous-time IMU noise densities (EuRoC ``imu0/sensor.yaml`` names; P2 Table 1 values fit too)."""

    gyroscope_noise_density: float  # rad/s/sqrt(Hz)
    gyroscope_random_walk: float  # rad/s^2/sqrt(Hz)
    accelerometer_noise_density: float  # m/s^2/sqrt(Hz)
    accelerometer_random_walk: float  # m/s^3/sqrt(Hz)
    rate_hz: float = 200.0


def read_yaml(path):
    """Parse a YAML file, accepting the OpenCV-style ``%YAML:1.0`` first line that EuRoC files carry."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise InputFileError(path, f"cannot read: {exc.strerror}") from exc
    lines = text.splitlines()
    if lines and lines[0].startswith("%YAML:"):
        lines[0] = "# " + lines[0]
    try:
        data = yaml.safe_load("\n".join(lines))
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        raise InputFileError(path, f"invalid YAML: {exc}", line=mark.line + 1 if mark else None) from exc
    if not isinstance(data, dict):
        raise InputFileError(path, "expected a mapping of calibration fields at the top level")
    return data


def _field(data, key, path):
    if key not in data:
        raise InputFileError(path, f"missing field '{key}'")
    return data[key]


def _floats(value, key, path, count):
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise InputFileError(path, f"field '{key}' must be a list of {count} numbers") from exc
    if arr.size != count or not np.all(np.isfinite(arr)):
        raise InputFileError(path, f"field '{key}' must hold {count} finite numbers, got {arr.size}")
    return arr


def _matrix4(data, key, path):
    block = _field(data, key, path)
    values = block.get("data") if isinstance(block, dict) else block
    T = _floats(values, key, path, 16).reshape(4, 4)
    R = T[:3, :3]
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-5) or not np.allclose(T[3], [0, 0, 0, 1]):
        raise InputFileError(path, f"field '{key}' is not a rigid transform (rotation not orthonormal)")
    return T


def read_euroc_camera_yaml(path):
    """Read an EuRoC ``camX/sensor.yaml``."""
    data = read_yaml(path)
    model = _field(data, "camera_model", path)
    if model != "pinhole":
        raise InputFileError(path, f"camera_model '{model}' is not supported (expected 'pinhole')")
    resolution = _floats(_field(data, "resolution", path), "resolution", path, 2)
    return CameraCalibration(
        intrinsics=_floats(_field(data, "intrinsics", path), "intrinsics", path, 4),
        distortion_model=str(_field(data, "distortion_model", path)),
        distortion=_floats(_field(data, "distortion_coefficients", path), "distortion_coefficients", path, 4),
        width=int(resolution[0]),
        height=int(resolution[1]),
        T_BC=_matrix4(data, "T_BS", path),
        rate_hz=float(data.get("rate_hz", 0.0)),
    )


def read_euroc_imu_yaml(path):
    """Read an EuRoC ``imu0/sensor.yaml`` (noise densities and random walks)."""
    data = read_yaml(path)
    values = {}
    for key in ("gyroscope_noise_density", "gyroscope_random_walk", "accelerometer_noise_density",
                "accelerometer_random_walk"):  # fmt: skip
        value = _field(data, key, path)
        try:
            values[key] = float(value)
        except (TypeError, ValueError) as exc:
            raise InputFileError(path, f"field '{key}' must be a number, got {value!r}") from exc
        if not (values[key] > 0 and np.isfinite(values[key])):
            raise InputFileError(path, f"field '{key}' must be a positive number, got {value!r}")
    return ImuNoise(**values, rate_hz=float(data.get("rate_hz", 200.0)))
