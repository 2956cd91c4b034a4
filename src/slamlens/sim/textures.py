"""Wall textures for the photometric replay: patches of real EuRoC images blended into a periodic canvas, and
its mipmap pyramid.

The canvas repeats with its size (texture coordinates wrap), so one texture covers any wall; each face of the
scene reads it at its own offset. Patches are square cuts of the real frames (V1_01's room: posters, cables,
the floor mat, the Vicon cameras), pasted at random places with a raised-cosine weight so that no straight
patch seam appears (a seam would be a long, perfectly straight edge, a feature no real wall has).
The pyramid is the box-filtered mipmap chain (each level the 2 x 2 mean of the one below, exact for a
periodic canvas), sampled trilinearly by :mod:`slamlens.sim.raycast`.
"""

from pathlib import Path

import cv2
import numpy as np

from slamlens.io.errors import InputFileError


def real_frames(folder, limit=None):
    """The 8-bit grey frames of a EuRoC ``mav0/cam0/data`` folder (or any folder of PNGs), sorted by name."""
    folder = Path(folder)
    paths = sorted(folder.glob("*.png"))
    if not paths:
        raise InputFileError(folder, "no PNG images to cut texture patches from")
    frames = []
    for path in paths[:limit]:
        image = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
        if image is None:
            raise InputFileError(path, "not a readable PNG image")
        frames.append(image)
    return frames


def synthetic_frames(rng, count=4, shape=(480, 752)):
    """Stand-in source images (band-limited noise with edges) when no real frames are available."""
    frames = []
    for _ in range(count):
        noise = rng.normal(size=(shape[0] // 8, shape[1] // 8)).astype(np.float32)
        base = cv2.resize(noise, (shape[1], shape[0]), interpolation=cv2.INTER_CUBIC)
        fine = cv2.GaussianBlur(rng.normal(size=shape).astype(np.float32), (0, 0), 1.5)
        image = 128 + 40 * base + 25 * fine + 60 * np.sign(base) * (np.abs(base) > 1.2)
        frames.append(np.clip(image, 0, 255).astype(np.uint8))
    return frames


def patch_canvas(frames, rng, size=2048, patch=(64, 200), coverage=1.5, margin=60):
    """A periodic ``size`` x ``size`` float32 canvas in [0, 1] of feathered patches cut from ``frames``.

    ``patch``: (min, max) patch side in pixels; ``coverage``: patch area pasted per canvas area (each texel is
    covered about this many times; the holes random placement leaves are then filled patch by patch); ``margin``: frame border (px) not cut from.
    """
    canvas = np.zeros((size, size), np.float64)
    weight = np.zeros((size, size))
    pasted = 0.0
    while True:
        if pasted < coverage * size * size:
            row, col = int(rng.integers(size)), int(rng.integers(size))
        else:  # then patch every hole the random placement left, each patch centred on one
            holes = np.flatnonzero(weight < 0.2)
            if holes.size == 0:
                break
            row, col = divmod(int(holes[rng.integers(holes.size)]), size)
        side = int(rng.integers(patch[0], patch[1] + 1))
        frame = frames[int(rng.integers(len(frames)))]
        h, w = frame.shape
        # Away from the frame border (the real lens' dark, vignetted corners), and not a black or blank cut.
        y0 = int(rng.integers(margin, h - margin - side))
        x0 = int(rng.integers(margin, w - margin - side))
        cut = frame[y0:y0 + side, x0:x0 + side].astype(np.float64) / 255.0
        if cut.mean() < 0.12 or cut.std() < 0.02:
            continue
        cut = np.rot90(cut, int(rng.integers(4)))
        if rng.random() < 0.5:
            cut = cut[:, ::-1]
        # Flat in the middle, a raised-cosine edge over the outer sixth: blends seams without ghosting the patch.
        window = np.minimum(1.0, 3.0 * np.sin(np.pi * (np.arange(side) + 0.5) / side)) ** 2
        feather = np.outer(window, window)
        rows = (row - side // 2 + np.arange(side)) % size
        cols = (col - side // 2 + np.arange(side)) % size
        canvas[np.ix_(rows, cols)] += feather * cut
        weight[np.ix_(rows, cols)] += feather
        pasted += float(feather.sum())
    texture = canvas / weight
    # Overlapping feathered patches average their contrast away; restore the source frames' spread.
    source_std = np.mean([f.std() / 255.0 for f in frames])
    texture = (texture - texture.mean()) * (source_std / max(texture.std(), 1e-6)) + 0.45
    return np.clip(texture, 0.02, 1.0).astype(np.float32)


def mipmaps(texture, min_size=8):
    """The box-filtered mipmap chain of a periodic square texture whose side is a power of two."""
    levels = [np.ascontiguousarray(texture, np.float32)]
    if texture.shape[0] != texture.shape[1] or texture.shape[0] & (texture.shape[0] - 1):
        raise ValueError(f"a mipmapped texture must be square with a power-of-two side, got {texture.shape}")
    while levels[-1].shape[0] > min_size:
        t = levels[-1]
        levels.append(np.ascontiguousarray(0.25 * (t[0::2, 0::2] + t[1::2, 0::2] + t[0::2, 1::2] + t[1::2, 1::2])))
    return levels
