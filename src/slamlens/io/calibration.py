"""Sensor calibration: cameras (intrinsics, distortion, T_BC), IMU noise (:class:`slamlens.models.ImuNoise`), and
the EuRoC ``sensor.yaml`` reader."""

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from slamlens.io.errors import InputFileError
from slamlens.io.text import read_input_text
from slamlens.models import Camera, ImuNoise, StereoRig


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
        return Camera(self.intrinsics, self.distortion_model, self.distortion, self.width, self.height)


def read_yaml(path):
    """Parse a YAML file, accepting the OpenCV-style ``%YAML:1.0`` first line that EuRoC files carry."""
    path = Path(path)
    lines = read_input_text(path).splitlines()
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


def yaml_field(data, key, path, where=""):
    if not isinstance(data, dict) or key not in data:
        raise InputFileError(path, f"missing field '{where}{key}'")
    return data[key]


def yaml_floats(value, key, path, count):
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise InputFileError(path, f"field '{key}' must be a list of {count} numbers") from exc
    if arr.size != count or not np.all(np.isfinite(arr)):
        raise InputFileError(path, f"field '{key}' must hold {count} finite numbers, got {arr.size}")
    return arr


def _matrix4(data, key, path, where=""):
    block = yaml_field(data, key, path, where)
    values = block.get("data") if isinstance(block, dict) else block
    T = yaml_floats(values, f"{where}{key}", path, 16).reshape(4, 4)
    R = T[:3, :3]
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-5) or not np.allclose(T[3], [0, 0, 0, 1]):
        raise InputFileError(path, f"field '{where}{key}' is not a rigid transform (rotation not orthonormal)")
    return T


def camera_from_dict(data, path, where=""):
    """A CameraCalibration from EuRoC ``sensor.yaml`` fields (also the stream's ``cameras`` entries).

    ``where`` prefixes field names in error messages (e.g. ``cameras[1].``) for nested entries.
    """
    model = yaml_field(data, "camera_model", path, where)
    if model != "pinhole":
        raise InputFileError(path, f"{where}camera_model '{model}' is not supported (expected 'pinhole')")
    resolution = yaml_floats(yaml_field(data, "resolution", path, where), f"{where}resolution", path, 2)
    return CameraCalibration(
        intrinsics=yaml_floats(yaml_field(data, "intrinsics", path, where), f"{where}intrinsics", path, 4),
        distortion_model=str(yaml_field(data, "distortion_model", path, where)),
        distortion=yaml_floats(yaml_field(data, "distortion_coefficients", path, where), f"{where}distortion_coefficients",
                           path, 4),  # fmt: skip
        width=int(resolution[0]),
        height=int(resolution[1]),
        T_BC=_matrix4(data, "T_BS", path, where),
        rate_hz=float(data.get("rate_hz", 0.0)),
    )


def camera_to_dict(camera):
    """The EuRoC ``sensor.yaml`` fields of a camera (inverse of :func:`camera_from_dict`)."""
    return {
        "camera_model": "pinhole",
        "rate_hz": float(camera.rate_hz),
        "resolution": [int(camera.width), int(camera.height)],
        "intrinsics": [float(x) for x in camera.intrinsics],
        "distortion_model": str(camera.distortion_model),
        "distortion_coefficients": [float(x) for x in camera.distortion],
        "T_BS": {"rows": 4, "cols": 4, "data": [float(x) for x in np.asarray(camera.T_BC).reshape(-1)]},
    }


def read_euroc_camera_yaml(path):
    """Read an EuRoC ``camX/sensor.yaml``."""
    return camera_from_dict(read_yaml(path), path)


def stereo_rig(left, right):
    """The C++ stereo rig (:class:`slamlens.models.StereoRig`) of two CameraCalibrations, left first."""
    return StereoRig(left.camera(), left.T_BC, right.camera(), right.T_BC)


def read_euroc_stereo_rig(cam0_yaml, cam1_yaml):
    """The stereo rig of two EuRoC ``camX/sensor.yaml`` files (intrinsics, distortion, T_BS as T_BC)."""
    return stereo_rig(read_euroc_camera_yaml(cam0_yaml), read_euroc_camera_yaml(cam1_yaml))


IMU_NOISE_FIELDS = ImuNoise.FIELDS[:4]  # the densities; rate_hz is optional in the file


def imu_noise_from_dict(data, path, where="", allow_zero=False):
    """ImuNoise from EuRoC ``imu0/sensor.yaml`` fields (also the stream's ``imu`` entry).

    ``allow_zero`` accepts zero densities (noise-free simulations write them).
    """
    values = {}
    for key in IMU_NOISE_FIELDS:
        value = yaml_field(data, key, path, where)
        try:
            values[key] = float(value)
        except (TypeError, ValueError) as exc:
            raise InputFileError(path, f"field '{where}{key}' must be a number, got {value!r}") from exc
        ok = values[key] >= 0 if allow_zero else values[key] > 0
        if not (ok and np.isfinite(values[key])):
            kind = "non-negative" if allow_zero else "positive"
            raise InputFileError(path, f"field '{where}{key}' must be a {kind} number, got {value!r}")
    return ImuNoise(**values, rate_hz=float(data.get("rate_hz", 200.0)))


def imu_noise_to_dict(noise):
    """The EuRoC ``imu0/sensor.yaml`` fields of an ImuNoise."""
    return {"rate_hz": float(noise.rate_hz), **{key: float(getattr(noise, key)) for key in IMU_NOISE_FIELDS}}


def read_euroc_imu_yaml(path):
    """Read an EuRoC ``imu0/sensor.yaml`` (noise densities and random walks)."""
    return imu_noise_from_dict(read_yaml(path), path)
