"""Photometric replay: render a real EuRoC trajectory into a EuRoC ASL folder of stereo images.

``slamlens simulate euroc-replay --groundtruth GT --render --out DIR`` (docs/rendered-replay.md). The trajectory,
IMU and true states are those of the feature replay (:func:`slamlens.sim.euroc_replay.replay_signals`); the
images are ray cast (:mod:`slamlens.sim.raycast`) from a textured room with clutter
(:mod:`slamlens.sim.textured_scene`, textures from real V1_01 frames, :mod:`slamlens.sim.textures`) through
EuRoC's calibrated stereo pair and exposed by :mod:`slamlens.sim.photometry`. Every random draw comes from the
seed: the scene and IMU from ``default_rng(seed)``, each image's exposure drift and noise from streams keyed by
(seed, camera, frame), so a seed fixes every byte of the folder.
"""

from dataclasses import asdict, dataclass, field
from pathlib import Path

import cv2
import numpy as np
import yaml
from tqdm import tqdm

from slamlens import lie
from slamlens.io.states import read_groundtruth
from slamlens.sim.euroc_calibration import euroc_cameras
from slamlens.sim.euroc_folder import (folder_written_atomically, write_camera_folder, write_groundtruth_folder,
                                       write_imu_folder)  # fmt: skip
from slamlens.sim.euroc_replay import ReplayConfig, replay_signals, room_box
from slamlens.sim.observe import yaml_safe
from slamlens.sim.photometry import SensorConfig, expose, exposure_series, lighting, subframe_count, vignette
from slamlens.sim.raycast import SceneRenderer
from slamlens.sim.textured_scene import build_scene
from slamlens.sim.textures import mipmaps, patch_canvas, real_frames, synthetic_frames


# The renderer's version, in every render.yaml and in the key of every cached rendered stream: bumped whenever
# the same seed and settings give different images, so that no folder or stream of an older renderer is reused.
RENDER_VERSION = 2


def rendered_by_this_version(folder):
    """Whether ``folder`` is a complete rendered EuRoC folder written by this RENDER_VERSION."""
    path = Path(folder) / "render.yaml"
    if not path.is_file():
        return False
    record = yaml.safe_load(path.read_text()) or {}
    return record.get("renderer_version") == RENDER_VERSION


@dataclass
class SceneConfig:
    """The textured scene: clutter boxes, their clearance from the flight, texture scale and source."""

    clutter: int = 12
    clearance_m: float = 0.8
    texel_m: float = 0.006  # ~ a real V1_01 pixel at 3 m, so the patches keep their real scale
    texture_size: int = 2048
    texture_source: str = None  # folder of PNGs; None: the shared V1_01_easy_head cam0 frames, else synthetic


@dataclass
class RenderConfig:
    """Everything a photometric replay takes besides the ground truth and the seed."""

    replay: ReplayConfig = field(default_factory=ReplayConfig)
    scene: SceneConfig = field(default_factory=SceneConfig)
    sensor: SensorConfig = field(default_factory=SensorConfig)
    png_compression: int = 1  # zlib level: 1 is fast, images are ~15 % larger than at 9


def render_config_from_yaml(path, replay_config):
    """A RenderConfig around ``replay_config`` with the ``scene``, ``sensor`` and ``png_compression`` fields of a
    YAML file (None: the defaults); an unknown key is an error naming the file and the key."""
    from dataclasses import fields, replace

    from slamlens.io.calibration import read_yaml
    from slamlens.io.errors import InputFileError

    config = RenderConfig(replay=replay_config)
    if path is None:
        return config
    data = read_yaml(path)
    for key, value in data.items():
        if key == "png_compression":
            config = replace(config, png_compression=int(value))
        elif key in ("scene", "sensor"):
            section = getattr(config, key)
            known = {f.name for f in fields(section)}
            if not isinstance(value, dict) or not set(value) <= known:
                bad = sorted(set(value) - known) if isinstance(value, dict) else value
                raise InputFileError(path, f"'{key}': unknown setting(s) {bad}; expected some of {sorted(known)}")
            config = replace(config, **{key: replace(section, **value)})
        else:
            raise InputFileError(path, f"unknown section '{key}': expected scene, sensor or png_compression")
    return config


def default_texture_source():
    from slamlens.datasets.paths import shared_data_dir

    data = shared_data_dir(required=False)
    folder = None if data is None else data / "euroc" / "V1_01_easy_head" / "mav0" / "cam0" / "data"
    return folder if folder is not None and folder.is_dir() else None


def make_renderer(config, trajectory, lo, hi, rng):
    """Scene + texture for a flight through ``trajectory`` (positions) in the room [lo, hi]."""
    sc = config.scene
    source = sc.texture_source or default_texture_source()
    frames = real_frames(source) if source is not None else synthetic_frames(rng)
    texture = patch_canvas(frames, rng, size=sc.texture_size)
    scene = build_scene(lo, hi, trajectory, rng, clutter=sc.clutter, clearance=sc.clearance_m, texel_m=sc.texel_m,
                        texture_size=sc.texture_size)  # fmt: skip
    return SceneRenderer(scene, mipmaps(texture), euroc_cameras()), (str(source) if source else "synthetic")


def render_frame(renderer, sensor, spline, t_s, exposure_ms, cam, light):
    """Mean radiance over the exposure centred at ``t_s`` (sub-frames) for camera ``cam``; sub-frame count."""
    kin = spline.kinematics(np.array([t_s]))
    focal = renderer.cameras[cam].intrinsics[0]
    n = subframe_count(sensor, exposure_ms, kin.omega[0], kin.v[0], focal)
    half = 0.5 * exposure_ms * 1e-3
    times = np.clip(t_s + (np.linspace(-half, half, n) if n > 1 else np.zeros(1)), spline.t_min, spline.t_max)
    sub = spline.kinematics(times)
    q = spline.quaternions(times)
    total = None
    for i in range(n):
        total = renderer.radiance(cam, lie.quat_to_rot(q[i]), sub.p[i], out=total, accumulate=i > 0)
    total *= np.float32(light / n)
    return total, n


def render_euroc_replay(out, groundtruth, seed=0, config=None, real_imu=None, progress=True, meta=None):
    """Render ``groundtruth`` (NavStates) into the EuRoC ASL folder ``out``; returns a summary dict."""
    config = config or RenderConfig()
    c = config.replay
    if c.mono:
        raise ValueError("--render writes both cameras of a EuRoC folder; --mono is for feature replays")
    if getattr(c, "camera", "euroc") != "euroc":
        raise ValueError(f"--render draws EuRoC's VI-Sensor pair; camera {c.camera!r} is for feature replays")
    rng = np.random.default_rng(seed)
    signals = replay_signals(groundtruth, c, rng, real_imu)
    truth = signals.truth
    if truth.b_g is None:
        raise ValueError("--render with --imu real needs a ground truth with biases (an ASL states CSV, e.g. "
                         "groundtruth/V1_02_medium_states.csv): state_groundtruth_estimate0 carries them")  # fmt: skip
    lo, hi = room_box(groundtruth.p, c)
    renderer, texture_source = make_renderer(config, groundtruth.p, lo, hi, rng)
    frame_samples = np.arange(0, len(signals.t_ns), c.frame_every)
    t_frames_ns = signals.t_ns[frame_samples]
    t0_gt = int(groundtruth.t_ns[0])
    t_frames = (t_frames_ns - t0_gt) * 1e-9
    sensor = config.sensor
    exposures = [exposure_series(sensor, t_frames, np.random.default_rng([seed, 1, cam])) for cam in (0, 1)]
    vignettes = [vignette(sensor, rays) for rays in renderer.rays]
    gains = (1.0, sensor.right_gain)
    subframes = []
    png = [cv2.IMWRITE_PNG_COMPRESSION, int(config.png_compression)]
    with folder_written_atomically(out) as folder:
        mav0 = folder / "mav0"
        image_dirs = [write_camera_folder(mav0, name, cam, t_frames_ns)
                      for name, cam in zip(("cam0", "cam1"), renderer.cameras, strict=True)]  # fmt: skip
        bar = tqdm(range(len(frame_samples)), desc="rendering frames", unit="frame", disable=not progress)
        for k in bar:
            light = lighting(sensor, t_frames[k] - t_frames[0])
            for cam in (0, 1):
                radiance, n = render_frame(renderer, sensor, signals.spline, t_frames[k], exposures[cam][k], cam,
                                           light)  # fmt: skip
                if vignettes[cam] is not None:
                    radiance *= vignettes[cam]
                image = expose(sensor, radiance, exposures[cam][k], gains[cam],
                               np.random.default_rng([seed, 2, cam, k]))  # fmt: skip
                path = image_dirs[cam] / f"{int(t_frames_ns[k])}.png"
                if not cv2.imwrite(str(path), image, png):
                    raise OSError(f"{path}: could not write the rendered image")
                subframes.append(n)
        write_imu_folder(mav0, signals.noise, signals.t_ns, signals.omega, signals.accel)
        write_groundtruth_folder(mav0, truth)
        summary = {"frames": int(len(frame_samples)), "duration_s": float(t_frames[-1] - t_frames[0]),
                   "subframes_mean": float(np.mean(subframes)), "subframes_max": int(np.max(subframes)),
                   "exposure_ms_range": [float(min(e.min() for e in exposures)),
                                         float(max(e.max() for e in exposures))],
                   "room": [lo.tolist(), hi.tolist()], "clutter_boxes": int(len(renderer.scene.boxes_lo)),
                   "boxes": [[b_lo.tolist(), b_hi.tolist()]
                             for b_lo, b_hi in zip(renderer.scene.boxes_lo, renderer.scene.boxes_hi, strict=True)],
                   "texture_source": texture_source}  # fmt: skip
        record = {"renderer": "slamlens photometric euroc-replay", "renderer_version": RENDER_VERSION,
                  "seed": int(seed), "config": yaml_safe(asdict(config)), "summary": summary,
                  **(meta or {})}  # fmt: skip
        (folder / "render.yaml").write_text(yaml.safe_dump(record, sort_keys=False))
    return summary


def render_euroc_replay_file(out, groundtruth_file, seed=0, config=None, imu_file=None, progress=True):
    """:func:`render_euroc_replay` of a ground-truth file (TUM or ASL states CSV)."""
    from slamlens.io.imu import read_imu_csv

    real_imu = read_imu_csv(imu_file, euroc=True) if imu_file is not None else None
    return render_euroc_replay(out, read_groundtruth(groundtruth_file), seed=seed, config=config, real_imu=real_imu,
                               progress=progress, meta={"groundtruth_file": str(Path(groundtruth_file)),
                                                        "imu_file": None if imu_file is None else str(imu_file)})
