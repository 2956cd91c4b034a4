"""Front-end output cached on disk, so every back end runs on the identical stream (P1 Sec. VI-A standardizes
its front end the same way). A cached stream is reused when its key matches: the input (folder or bag), a
fingerprint of its files (:meth:`SequenceInput.fingerprint`), the tracker, the frame limit and every field of
:class:`FrontendSettings`."""

import hashlib
import json
from dataclasses import asdict
from pathlib import Path

from slamlens.datasets.inputs import SequenceInput
from slamlens.frontend.run import run_frontend
from slamlens.frontend.settings import FRONTEND_VERSION, FrontendSettings


def frontend_identity(tracker, settings):
    """What, besides its input, determines a front end's output: the code's version, the tracker and every
    setting (a JSON-able dict; equal dicts, equal streams)."""
    return {"version": FRONTEND_VERSION, "tracker": tracker, "settings": asdict(settings)}


def cache_key(euroc_dir, tracker, settings, max_frames=None, groundtruth=None):
    """A short hash of everything that determines the front end's output stream (``euroc_dir``: a folder, or a
    :class:`SequenceInput`)."""
    source = SequenceInput.of(euroc_dir, groundtruth=groundtruth).check()
    payload = {**frontend_identity(tracker, settings), **source.fingerprint(), "max_frames": max_frames}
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
    """The stream folder (a Path) of ``tracker`` on ``euroc_dir`` (a folder, or a :class:`SequenceInput`) under
    ``cache_dir``: reused if a complete cache with the same key exists, else computed now (:func:`run_frontend`).
    ``log(message)`` is told which."""
    settings = settings or FrontendSettings()
    source = SequenceInput.of(euroc_dir, groundtruth=groundtruth)
    key = cache_key(source, tracker, settings, max_frames)
    name = source.name
    path = Path(cache_dir) / f"{name}-{tracker}-{key}"
    log = log or (lambda message: None)
    if cached_stream_is_valid(path, key):
        log(f"front end: reusing cached stream {path}")
        return path
    log(f"front end: running {tracker} on {source.path} into {path}")
    run_frontend(source, path, tracker, settings, max_frames=max_frames,
                 progress=progress, log=log, meta={"frontend_key": key})  # fmt: skip
    return path
