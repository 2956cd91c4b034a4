"""Point landmarks on the faces of an axis-aligned box (walls, and optionally floor and ceiling)."""

import numpy as np

FACES = ("x-", "x+", "y-", "y+", "z-", "z+")  # z- is the floor, z+ the ceiling


def box_face_areas(lo, hi, faces):
    size = np.asarray(hi, float) - np.asarray(lo, float)
    area = {"x": size[1] * size[2], "y": size[0] * size[2], "z": size[0] * size[1]}
    return np.array([area[f[0]] for f in faces])


def points_on_box(lo, hi, faces, density, rng):
    """Uniform random points on the given faces of the box [lo, hi], ``density`` points per square metre.

    Returns (M, 3). Each face gets round(area * density) points; the order is fixed, so a seed fixes the scene.
    """
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    chunks = []
    for face, area in zip(faces, box_face_areas(lo, hi, faces), strict=True):
        if face not in FACES:
            raise ValueError(f"unknown box face {face!r} (expected one of {FACES})")
        axis = "xyz".index(face[0])
        count = int(round(area * density))
        pts = lo + rng.uniform(size=(count, 3)) * (hi - lo)
        pts[:, axis] = lo[axis] if face[1] == "-" else hi[axis]
        chunks.append(pts)
    return np.concatenate(chunks) if chunks else np.empty((0, 3))
