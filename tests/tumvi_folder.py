"""A TUM-VI-style folder made from the shared V1_01 head: each EuRoC image re-rendered through TUM-VI's 512x512
equidistant fisheye lens (same camera pose, so EuRoC's extrinsics still hold), with TUM-VI's file layout:
``mav0/cam{0,1}`` PNGs and lists, ``mav0/imu0/data.csv``, ``mav0/mocap0/data.csv`` (poses) and the Kalibr files
``dso/camchain.yaml`` and ``dso/imu_config.yaml``."""

import shutil
from pathlib import Path

import cv2
import numpy as np
import yaml

from slamlens.io.calibration import read_euroc_camera_yaml, read_euroc_imu_yaml
from slamlens.sim.tumvi_calibration import tumvi_cameras

# Pixels within this radius of the principal point are re-rendered (the EuRoC lens sees about 45 degrees off
# axis, well inside it); the rest of the fisheye image stays black.
RENDER_RADIUS_PX = 230.0


def fisheye_maps(target, source):
    """cv2.remap maps: for each pixel of ``target`` (CameraCalibration), the ``source`` pixel of the same ray."""
    model, src = target.camera(), source.camera()
    u, v = np.meshgrid(np.arange(target.width, dtype=float), np.arange(target.height, dtype=float))
    uv = np.column_stack([u.ravel(), v.ravel()])
    inside = np.hypot(uv[:, 0] - target.intrinsics[2], uv[:, 1] - target.intrinsics[3]) < RENDER_RADIUS_PX
    rays = model.unproject(uv[inside])
    pix, valid = src.project(np.ascontiguousarray(rays))
    maps = np.full((uv.shape[0], 2), -1.0)
    maps[np.flatnonzero(inside)[valid]] = pix[valid]
    maps = maps.reshape(target.height, target.width, 2).astype(np.float32)
    return maps[..., 0], maps[..., 1]


def kalibr_camchain(cameras, topics=("/cam0/image_raw", "/cam1/image_raw")):
    return {f"cam{k}": {"camera_model": "pinhole", "distortion_model": c.distortion_model,
                        "intrinsics": [float(x) for x in c.intrinsics],
                        "distortion_coeffs": [float(x) for x in c.distortion], "resolution": [c.width, c.height],
                        "T_cam_imu": np.linalg.inv(c.T_BC).tolist(), "rostopic": topics[k]}
            for k, c in enumerate(cameras)}  # fmt: skip


def make_tumvi_folder(root, src_mav0, frames, groundtruth=None, distortion_model=None):
    """Write the folder under ``root`` (the sequence folder) from the first ``frames`` pairs of ``src_mav0``.

    ``groundtruth``: NavStates written as ``mocap0/data.csv``. ``distortion_model``: what the camchain claims
    (default: the lens's own, 'equidistant'); the images are always rendered through the fisheye."""
    root, src_mav0 = Path(root), Path(src_mav0)
    mav0 = root / "mav0"
    fisheyes = []
    for k, cam in enumerate(("cam0", "cam1")):
        source = read_euroc_camera_yaml(src_mav0 / cam / "sensor.yaml")
        target = tumvi_cameras()[k]
        target.T_BC = source.T_BC
        fisheyes.append(target)
        map_x, map_y = fisheye_maps(target, source)
        (mav0 / cam / "data").mkdir(parents=True)
        lines = (src_mav0 / cam / "data.csv").read_text().splitlines()
        (mav0 / cam / "data.csv").write_text("\n".join(lines[: frames + 1]) + "\n")
        for line in lines[1 : frames + 1]:
            name = line.split(",")[1].strip()
            image = cv2.imread(str(src_mav0 / cam / "data" / name), cv2.IMREAD_GRAYSCALE)
            cv2.imwrite(str(mav0 / cam / "data" / name), cv2.remap(image, map_x, map_y, cv2.INTER_LINEAR))
    (mav0 / "imu0").mkdir()
    shutil.copy(src_mav0 / "imu0" / "data.csv", mav0 / "imu0" / "data.csv")
    (root / "dso").mkdir()
    chain = kalibr_camchain(fisheyes)
    if distortion_model is not None:
        for entry in chain.values():
            entry["distortion_model"] = distortion_model
    (root / "dso" / "camchain.yaml").write_text(yaml.safe_dump(chain))
    noise = read_euroc_imu_yaml(src_mav0 / "imu0" / "sensor.yaml")
    imu = {"imu0": {**{key: float(v) for key, v in noise.as_dict().items() if key != "rate_hz"},
                    "update_rate": float(noise.rate_hz), "rostopic": "/imu0"}}  # fmt: skip
    (root / "dso" / "imu_config.yaml").write_text(yaml.safe_dump(imu))
    if groundtruth is not None:
        (mav0 / "mocap0").mkdir()
        rows = ["#timestamp [ns],p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z []"]
        rows += [f"{t}," + ",".join(f"{x:.9f}" for x in (*p, *q))
                 for t, p, q in zip(groundtruth.t_ns, groundtruth.p, groundtruth.q_wxyz)]  # fmt: skip
        (mav0 / "mocap0" / "data.csv").write_text("\n".join(rows) + "\n")
    return root
