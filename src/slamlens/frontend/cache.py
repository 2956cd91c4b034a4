"""Front-end output cached on disk, so every back end runs on the identical stream (P1 Sec. VI-A standardizes
its front end the same way). A cached stream is reused when its key matches: the input folder, a fingerprint of
its list/calibration files, the tracker, the frame limit and every field of :class:`FrontendSettings`."""

import hashlib
import json
from dataclasses import asdict
from pathlib import Path

from slamlens.frontend.run import run_frontend
from slamlens.frontend.settings import FRONTEND_VERSION, FrontendSettings

# Files whose change means the input changed (the PNGs are listed in the data.csv files).
FINGERPRINT_FILES = ("cam0/data.csv", "cam1/data.csv", "imu0/data.csv", "cam0/sensor.yaml", "cam1/sensor.yaml",
                     "imu0/sensor.yaml")  # fmt: skip


def cache_key(euroc_dir, tracker, settings, max_frames=None, groundtruth=None):
    """A short hash of everything that determines the front end's output stream."""
    from slamlens.datasets.euroc import mav0_folder

    root = mav0_folder(euroc_dir).resolve()
    files = {}
    for name in FINGERPRINT_FILES:
        path = root / name
        files[name] = [path.stat().st_size, path.stat().st_mtime_ns] if path.is_file() else None
    payload = {"version": FRONTEND_VERSION, "root": str(root), "files": files, "tracker": tracker,
               "max_frames": max_frames, "groundtruth": str(Path(groundtruth).resolve()) if groundtruth else None,
               "settings": asdict(settings)}  # fmt: skip
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:16]


def cached_stream_is_valid(path, key):
    from slamlens.io.errors import InputFileError
    from slamlens.io.stream import Stream

    try:
        return Stream.open(path).meta.get("frontend_key") == key
    except (InputFileError, OSError):
        return False


def ensure_frontend_stream(euroc_dir, cache_dir, tracker="brisk", settings=None, max_frames=None, groundtruth=None,
                           progress=False, log=None):  # fmt: skip
    """The stream folder (a Path) of ``tracker`` on ``euroc_dir`` under ``cache_dir``: reused if a complete cache
    with the same key exists, else computed now (:func:`run_frontend`). ``log(message)`` is told which."""
    from slamlens.datasets.euroc import mav0_folder

    settings = settings or FrontendSettings()
    key = cache_key(euroc_dir, tracker, settings, max_frames, groundtruth)
    name = mav0_folder(euroc_dir).resolve().parent.name
    path = Path(cache_dir) / f"{name}-{tracker}-{key}"
    log = log or (lambda message: None)
    if cached_stream_is_valid(path, key):
        log(f"front end: reusing cached stream {path}")
        return path
    log(f"front end: running {tracker} on {euroc_dir} into {path}")
    run_frontend(euroc_dir, path, tracker, settings, max_frames=max_frames, groundtruth=groundtruth,
                 progress=progress, log=log, meta={"frontend_key": key})  # fmt: skip
    return path
