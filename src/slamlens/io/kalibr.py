"""Kalibr's calibration files: the ``camchain`` yaml (``cam0``, ``cam1``: intrinsics, distortion, ``T_cam_imu``,
``rostopic``) and the IMU yaml (``imu0``: noise densities, random walks, ``update_rate``, ``rostopic``).

TUM-VI ships both (``dso/camchain.yaml``, ``dso/imu_config.yaml``); Kalibr writes them for any rig. Kalibr's
``T_cam_imu`` maps IMU points into the camera (T_CB); slamlens keeps T_BC, its inverse.
"""

from dataclasses import dataclass

import numpy as np

from slamlens.io.calibration import CameraCalibration, imu_noise_from_dict, read_yaml, yaml_field, yaml_floats
from slamlens.io.errors import InputFileError
from slamlens.models import ImuNoise

@dataclass
class KalibrCameras:
    """The cameras of a camchain file, in ``cam0, cam1, ...`` order, and the image topic each names (or None)."""

    cameras: list
    topics: list


def _rigid(value, key, path):
    T = yaml_floats(value, key, path, 16).reshape(4, 4)
    R = T[:3, :3]
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-5) or not np.allclose(T[3], [0, 0, 0, 1]):
        raise InputFileError(path, f"field '{key}' is not a rigid transform (rotation not orthonormal)")
    return T


def kalibr_camera(entry, path, name, rate_hz=0.0):
    """One ``camN`` entry of a camchain file as a CameraCalibration."""
    where = f"{name}."
    model = yaml_field(entry, "camera_model", path, where)
    if model != "pinhole":
        raise InputFileError(path, f"{where}camera_model '{model}' is not supported (expected 'pinhole'; "
                                   "Kalibr's omni / ds / eucm models are not)")  # fmt: skip
    distortion_model = str(yaml_field(entry, "distortion_model", path, where))
    coefficients = yaml_field(entry, "distortion_coeffs", path, where)
    resolution = yaml_floats(yaml_field(entry, "resolution", path, where), f"{where}resolution", path, 2)
    T_CB = _rigid(yaml_field(entry, "T_cam_imu", path, where), f"{where}T_cam_imu", path)
    camera = CameraCalibration(
        intrinsics=yaml_floats(yaml_field(entry, "intrinsics", path, where), f"{where}intrinsics", path, 4),
        distortion_model=distortion_model, distortion=yaml_floats(coefficients, f"{where}distortion_coeffs", path, 4),
        width=int(resolution[0]), height=int(resolution[1]), T_BC=np.linalg.inv(T_CB), rate_hz=float(rate_hz),
    )  # fmt: skip
    try:
        camera.distortion_model = camera.camera().distortion_model  # the C++ model's name for it
    except ValueError as exc:
        raise InputFileError(path, f"{where}{exc}") from exc
    return camera


def read_kalibr_camchain(path, rate_hz=0.0):
    """All ``camN`` entries of a Kalibr camchain yaml (at least one; ``cam0`` first)."""
    data = read_yaml(path)
    names = sorted((k for k in data if isinstance(k, str) and k.startswith("cam") and k[3:].isdigit()),
                   key=lambda k: int(k[3:]))  # fmt: skip
    if not names or names[0] != "cam0":
        raise InputFileError(path, "not a Kalibr camchain file: expected entries 'cam0' (and 'cam1' for stereo)")
    cameras = [kalibr_camera(data[name], path, name, rate_hz) for name in names]
    topics = [data[name].get("rostopic") if isinstance(data[name], dict) else None for name in names]
    return KalibrCameras(cameras=cameras, topics=topics)


def read_kalibr_imu(path):
    """The ``imu0`` entry of a Kalibr IMU yaml as ImuNoise, and its topic (or None)."""
    data = read_yaml(path)
    entry = yaml_field(data, "imu0", path)
    noise = imu_noise_from_dict(entry, path, where="imu0.")
    rate = entry.get("update_rate", noise.rate_hz)
    try:
        rate = float(rate)
    except (TypeError, ValueError) as exc:
        raise InputFileError(path, f"field 'imu0.update_rate' must be a number, got {rate!r}") from exc
    return ImuNoise(**{**noise.as_dict(), "rate_hz": rate}), entry.get("rostopic")


def is_kalibr_camchain(path):
    try:
        data = read_yaml(path)
    except (InputFileError, OSError):
        return False
    return isinstance(data.get("cam0"), dict) and "T_cam_imu" in data["cam0"]
