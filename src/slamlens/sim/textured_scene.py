"""The 3-D scene of the photometric replay: a textured room around the flight and box clutter inside it.

Every surface is a face of an axis-aligned box: the room's six inner faces (walls, floor z-, ceiling z+) and
the outer faces of the clutter boxes. A face is textured by the one periodic texture
(:mod:`slamlens.sim.textures`) at its own offset, scale (metres per texel) and albedo, so the faces look
different and no two share a pattern. Texture axes keep walls upright: a wall at constant x reads (y, -z), one
at constant y reads (x, -z), the floor and ceiling read (x, y).
"""

from dataclasses import dataclass

import numpy as np

@dataclass
class TexturedScene:
    """Room ``room_lo``/``room_hi``, clutter boxes ``boxes_lo``/``boxes_hi`` (B, 3), and per-face appearance.

    Face ids: the room's faces are ``2 * axis + side`` (side 0 the low face), box ``b``'s faces are
    ``6 + 6 * b + 2 * axis + side``. ``face_offset`` (F, 2) texels, ``face_texel_m`` (F,), ``face_albedo`` (F,).
    """

    room_lo: np.ndarray
    room_hi: np.ndarray
    boxes_lo: np.ndarray
    boxes_hi: np.ndarray
    face_offset: np.ndarray
    face_texel_m: np.ndarray
    face_albedo: np.ndarray

    @property
    def face_count(self):
        return 6 + 6 * len(self.boxes_lo)


def distance_to_box(points, lo, hi):
    """Euclidean distance of each point (N, 3) to the solid box [lo, hi] (0 inside)."""
    gap = np.maximum(np.maximum(lo - points, 0.0), points - hi)
    return np.linalg.norm(gap, axis=1)


def place_clutter(room_lo, room_hi, trajectory, rng, count, clearance, size_range=(0.3, 1.4), height_range=(0.3, 2.2)):
    """Up to ``count`` boxes standing on the floor, each at least ``clearance`` metres from every trajectory
    position (the camera never enters or grazes one) and inside the room. Returns (lo, hi), each (B, 3)."""
    lows, highs = [], []
    probe = trajectory[:: max(1, len(trajectory) // 2000)]
    for _ in range(40 * count):
        if len(lows) == count:
            break
        size = rng.uniform(*size_range, size=2)
        height = rng.uniform(*height_range)
        corner = rng.uniform(room_lo[:2], room_hi[:2] - size)
        lo = np.array([corner[0], corner[1], room_lo[2]])
        hi = np.array([corner[0] + size[0], corner[1] + size[1], min(room_lo[2] + height, room_hi[2] - 0.3)])
        if distance_to_box(probe, lo, hi).min() >= clearance:
            lows.append(lo)
            highs.append(hi)
    return np.reshape(lows, (-1, 3)), np.reshape(highs, (-1, 3))


def build_scene(room_lo, room_hi, trajectory, rng, clutter=12, clearance=0.8, texel_m=0.006, texture_size=2048):
    """A room with ``clutter`` boxes (fewer when the flight leaves no room for them) and random face looks."""
    boxes_lo, boxes_hi = place_clutter(np.asarray(room_lo, float), np.asarray(room_hi, float), trajectory, rng,
                                       clutter, clearance)  # fmt: skip
    faces = 6 + 6 * len(boxes_lo)
    return TexturedScene(room_lo=np.asarray(room_lo, float), room_hi=np.asarray(room_hi, float),
                         boxes_lo=boxes_lo, boxes_hi=boxes_hi,
                         face_offset=rng.uniform(0, texture_size, size=(faces, 2)),
                         face_texel_m=texel_m * rng.uniform(0.7, 1.4, size=faces),
                         face_albedo=rng.uniform(0.55, 1.15, size=faces))  # fmt: skip
