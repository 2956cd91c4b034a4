"""Writing a EuRoC ASL folder (``mav0/cam0``, ``cam1``, ``imu0``, ``state_groundtruth_estimate0``), atomically.

The folder is built under a hidden sibling (``.NAME.partial-PID``) and renamed to its name only when every file
is written, so an interrupted render leaves nothing that looks like a complete recording; the partial folder
is removed on any error (and is recognizable by its name if the process is killed).
"""

import contextlib
import os
import shutil
from pathlib import Path

import numpy as np

from slamlens.io.states import STATE_FORMATS

IMU_HEADER = ("#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
              "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]")  # fmt: skip
STATE_HEADER = ("#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], "
                "v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], "
                "b_w_RS_S_y [rad s^-1], b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], "
                "b_a_RS_S_z [m s^-2]")  # fmt: skip


@contextlib.contextmanager
def folder_written_atomically(out):
    """Yield a temporary folder that becomes ``out`` when the block finishes without error."""
    out = Path(out)
    if out.exists() and any(out.iterdir()):
        raise FileExistsError(f"{out}: already exists and is not empty (choose another --out or remove it)")
    out.parent.mkdir(parents=True, exist_ok=True)
    partial = out.parent / f".{out.name}.partial-{os.getpid()}"
    shutil.rmtree(partial, ignore_errors=True)
    partial.mkdir()
    try:
        yield partial
        if out.exists():
            out.rmdir()
        os.replace(partial, out)
    except BaseException:
        shutil.rmtree(partial, ignore_errors=True)
        raise


def _matrix(values):
    return ", ".join(f"{v:.12g}" for v in np.asarray(values, float).ravel())


def camera_yaml(calibration, name):
    """EuRoC's ``camX/sensor.yaml`` text of a CameraCalibration."""
    return (f"%YAML:1.0\nsensor_type: camera\ncomment: {name} (rendered by slamlens)\n\n"
            f"T_BS:\n  cols: 4\n  rows: 4\n  data: [{_matrix(calibration.T_BC)}]\n\n"
            f"rate_hz: {calibration.rate_hz:g}\nresolution: [{calibration.width}, {calibration.height}]\n"
            f"camera_model: pinhole\nintrinsics: [{_matrix(calibration.intrinsics)}] #fu, fv, cu, cv\n"
            f"distortion_model: {calibration.distortion_model}\n"
            f"distortion_coefficients: [{_matrix(calibration.distortion)}]\n")  # fmt: skip


def imu_yaml(noise):
    """EuRoC's ``imu0/sensor.yaml`` text of an ImuNoise (the IMU is the body frame)."""
    return (f"%YAML:1.0\nsensor_type: imu\ncomment: synthetic or recorded ADIS16448 (slamlens replay)\n\n"
            f"T_BS:\n  cols: 4\n  rows: 4\n  data: [{_matrix(np.eye(4))}]\nrate_hz: {noise.rate_hz:g}\n\n"
            f"gyroscope_noise_density: {noise.gyroscope_noise_density:.6g}\n"
            f"gyroscope_random_walk: {noise.gyroscope_random_walk:.6g}\n"
            f"accelerometer_noise_density: {noise.accelerometer_noise_density:.6g}\n"
            f"accelerometer_random_walk: {noise.accelerometer_random_walk:.6g}\n")  # fmt: skip


def write_camera_folder(mav0, name, calibration, t_ns):
    """``mav0/NAME/sensor.yaml`` and ``data.csv`` listing ``<t_ns>.png`` under ``data/`` (images written apart)."""
    folder = mav0 / name
    (folder / "data").mkdir(parents=True, exist_ok=True)
    (folder / "sensor.yaml").write_text(camera_yaml(calibration, name))
    lines = ["#timestamp [ns],filename", *(f"{int(t)},{int(t)}.png" for t in t_ns)]
    (folder / "data.csv").write_text("\n".join(lines) + "\n")
    return folder / "data"


def write_imu_folder(mav0, noise, t_ns, omega, accel):
    folder = mav0 / "imu0"
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "sensor.yaml").write_text(imu_yaml(noise))
    table = np.column_stack([omega, accel])
    rows = (f"{int(t)}," + ",".join(f"{x:.17g}" for x in row) for t, row in zip(t_ns, table, strict=True))
    (folder / "data.csv").write_text(IMU_HEADER + "\n" + "\n".join(rows) + "\n")


def write_groundtruth_folder(mav0, states):
    """``state_groundtruth_estimate0/data.csv`` in EuRoC's layout (position, quaternion w first, velocity,
    biases)."""
    folder = mav0 / "state_groundtruth_estimate0"
    folder.mkdir(parents=True, exist_ok=True)
    table = np.column_stack([states.p, states.q_wxyz, states.v, states.b_g, states.b_a])
    fmt = STATE_FORMATS[1]
    rows = (f"{int(t)}," + ",".join(fmt % x for x in row) for t, row in zip(states.t_ns, table, strict=True))
    (folder / "data.csv").write_text(STATE_HEADER + "\n" + "\n".join(rows) + "\n")
