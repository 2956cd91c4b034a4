"""Ray casting a :class:`~slamlens.sim.textured_scene.TexturedScene` through a calibrated camera.

Each pixel's ray is the C++ camera model's ``unproject`` of the pixel centre (pinhole + radial-tangential of
``sensor.yaml``, the model the front end undistorts with), computed once per camera; the renderer never
evaluates a distortion model of its own, so a scene point projected by ``Camera.project`` lands where the
renderer draws it (up to the model's own project/unproject round trip).

Per image: rays to the world, exit distance from the room (the camera is inside it), entry distance into each
clutter box (slab test) on the image rectangle its view cone covers, the nearest hit wins. Texture lookup is
trilinear mipmapping: the level from the pixel's footprint on the surface, ``distance * pixel_angle /
cos(incidence)`` in texels (the major axis of the footprint ellipse, so slanted and distant surfaces are
low-passed instead of aliasing), bilinear within the two nearest levels (:class:`MipAtlas`), blended.
Arrays are per-axis (H, W) float32 planes: numpy's fastest layout for these few operations per pixel.
"""

import cv2
import numpy as np

COARSE = 8  # pixel step of the grid on which box view cones are tested before the exact slab test


class PixelRays:
    """Unit rays of every pixel centre in the camera frame (three (H, W) planes) and each pixel's angular size."""

    def __init__(self, calibration):
        self.calibration = calibration
        self.width, self.height = calibration.width, calibration.height
        model = calibration.camera()
        u, v = np.meshgrid(np.arange(self.width, dtype=float), np.arange(self.height, dtype=float))
        rays = model.unproject(np.column_stack([u.ravel(), v.ravel()]))
        rays /= np.linalg.norm(rays, axis=1, keepdims=True)
        grid = rays.reshape(self.height, self.width, 3)
        du = np.linalg.norm(np.diff(grid, axis=1), axis=2)
        dv = np.linalg.norm(np.diff(grid, axis=0), axis=2)
        du = np.concatenate([du, du[:, -1:]], axis=1)
        dv = np.concatenate([dv, dv[-1:, :]], axis=0)
        self.planes = [np.ascontiguousarray(grid[:, :, i], np.float32) for i in range(3)]
        self.pixel_angle = np.maximum(du, dv).astype(np.float32)
        self.coarse = grid[::COARSE, ::COARSE].reshape(-1, 3)
        self.coarse_shape = grid[::COARSE, ::COARSE].shape[:2]
        self.coarse_angle = float(self.pixel_angle.max()) * COARSE * 1.5


class MipAtlas:
    """A mipmap chain packed into one image, each level framed by a one-texel border copied from its opposite
    side, so a single bilinear ``cv2.remap`` of the atlas samples any level of the periodic texture."""

    def __init__(self, levels):
        self.sizes = [lvl.shape[0] for lvl in levels]
        base = self.sizes[0] + 2
        height = max(base, sum(s + 2 for s in self.sizes[1:]))
        self.image = np.zeros((height, base + self.sizes[1] + 2 if len(levels) > 1 else base), np.float32)
        self.origin = []
        row = 0
        for i, level in enumerate(levels):
            x0, y0 = (0, 0) if i == 0 else (base, row)
            self.image[y0:y0 + level.shape[0] + 2, x0:x0 + level.shape[1] + 2] = np.pad(level, 1, mode="wrap")
            self.origin.append((x0 + 1, y0 + 1))
            if i > 0:
                row += level.shape[0] + 2
        self.scale = np.exp2(-np.arange(len(levels))).astype(np.float32)
        self.offset = (np.array(self.origin, np.float32) - np.float32(0.5)).astype(np.float32)

    @property
    def levels(self):
        return len(self.sizes)

    def sample(self, s, r, level):
        """Bilinear samples at level-0 texel coordinates (s, r), wrapped into [0, size of level 0) (float32
        planes), in mip ``level`` (int planes)."""
        scale = self.scale[level]
        # Texel centres: level-0 texel i covers [i - 0.5, i + 0.5]; level l's texel j covers 2^l of them. A
        # wrapped coordinate maps into [-0.5, size_l - 0.5), inside the level's one-texel border.
        x = (s + np.float32(0.5)) * scale + self.offset[level, 0]
        y = (r + np.float32(0.5)) * scale + self.offset[level, 1]
        return cv2.remap(self.image, x, y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)


def camera_pose(R_WB, p_WB, T_BC):
    """(R_WC, centre of the camera in W) of body pose (R_WB, p_WB)."""
    return R_WB @ T_BC[:3, :3], p_WB + R_WB @ T_BC[:3, 3]


def world_rays(rays, R_WC):
    """The pixel rays rotated into the world: three (H, W) float32 planes."""
    R = R_WC.astype(np.float32)
    x, y, z = rays.planes
    return [R[i, 0] * x + R[i, 1] * y + R[i, 2] * z for i in range(3)]


def room_exit(origin, d, lo, hi):
    """Distance to the room's inner faces along rays ``d`` from ``origin`` inside it, and the face hit."""
    t, face = None, None
    for axis in range(3):
        with np.errstate(divide="ignore", invalid="ignore"):
            t_axis = np.where(d[axis] > 0, np.float32(hi[axis] - origin[axis]), np.float32(lo[axis] - origin[axis]))
            t_axis /= d[axis]
        t_axis[~(t_axis >= 0)] = np.inf
        face_axis = np.where(d[axis] > 0, 2 * axis + 1, 2 * axis).astype(np.int32)
        if t is None:
            t, face = t_axis, face_axis
        else:
            closer = t_axis < t
            t = np.where(closer, t_axis, t)
            face = np.where(closer, face_axis, face)
    return t, face


def box_entry(origin, d, lo, hi):
    """Entry distance into a solid box along rays ``d`` (inf where missed) and the face entered (low face 0)."""
    near, far, face = None, None, None
    for axis in range(3):
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = np.float32(1.0) / d[axis]
            t1 = np.float32(lo[axis] - origin[axis]) * inv
            t2 = np.float32(hi[axis] - origin[axis]) * inv
        a, b = np.fmin(t1, t2), np.fmax(t1, t2)
        # A ray travelling +axis enters through the low face (side 0), one travelling -axis through the high face.
        f = np.where(d[axis] > 0, 2 * axis, 2 * axis + 1).astype(np.int32)
        if near is None:
            near, far, face = a, b, f
        else:
            later = a > near
            near = np.where(later, a, near)
            face = np.where(later, f, face)
            far = np.fmin(far, b)
    return np.where((near <= far) & (near > 0), near, np.float32(np.inf)), face


def _cone_rectangle(rays, R_WC, origin, lo, hi):
    """Pixel rectangle (r0, r1, c0, c1) that holds every ray meeting the box's bounding sphere, or None."""
    centre, radius = 0.5 * (lo + hi), 0.5 * np.linalg.norm(hi - lo)
    to_centre = centre - origin
    dist = np.linalg.norm(to_centre)
    if dist <= radius * 1.05:
        return 0, rays.height, 0, rays.width
    axis_C = R_WC.T @ (to_centre / dist)
    if axis_C[2] < -0.99:
        return None
    cos_cone = np.cos(min(np.pi, np.arcsin(radius / dist) + rays.coarse_angle))
    hits = (rays.coarse @ axis_C >= cos_cone).reshape(rays.coarse_shape)
    if not hits.any():
        return None
    rows, cols = np.flatnonzero(hits.any(axis=1)), np.flatnonzero(hits.any(axis=0))
    return (max(0, (rows[0] - 1) * COARSE), min(rays.height, (rows[-1] + 2) * COARSE),
            max(0, (cols[0] - 1) * COARSE), min(rays.width, (cols[-1] + 2) * COARSE))  # fmt: skip


def cast(scene, rays, R_WC, origin):
    """Nearest hit of every pixel's ray: distance (H, W), face id (H, W) and world ray planes."""
    origin = np.asarray(origin, float)
    d = world_rays(rays, R_WC)
    t, face = room_exit(origin, d, scene.room_lo, scene.room_hi)
    for b in range(len(scene.boxes_lo)):
        lo, hi = scene.boxes_lo[b], scene.boxes_hi[b]
        rect = _cone_rectangle(rays, R_WC, origin, lo, hi)
        if rect is None:
            continue
        win = np.s_[rect[0]:rect[1], rect[2]:rect[3]]
        t_box, face_box = box_entry(origin, [plane[win] for plane in d], lo, hi)
        closer = t_box < t[win]
        t[win][closer] = t_box[closer]
        face[win][closer] = 6 + 6 * b + face_box[closer]
    return t, face, d


def texture_coordinates(scene, t, face, d, origin, texture_size):
    """Level-0 texel coordinates (s, r) of each hit wrapped into the periodic texture of side ``texture_size``,
    the incidence cosine and texels per metre (float32 planes).

    Texture axes keep walls upright: a face at constant x reads (y, -z), at constant y (x, -z), floor and
    ceiling (x, y)."""
    points = [np.float32(origin[i]) + t * d[i] for i in range(3)]
    axis = (face % 6) // 2
    on_x, on_y = axis == 0, axis == 1
    s = np.where(on_x, points[1], points[0])
    r = np.where(on_x | on_y, -points[2], points[1])
    cos_inc = np.abs(np.where(on_x, d[0], np.where(on_y, d[1], d[2])))
    inv_texel = np.take((1.0 / scene.face_texel_m).astype(np.float32), face)
    size, inv_size = np.float32(texture_size), np.float32(1.0 / texture_size)
    s = s * inv_texel + np.take(scene.face_offset[:, 0].astype(np.float32), face)
    r = r * inv_texel + np.take(scene.face_offset[:, 1].astype(np.float32), face)
    s -= size * np.floor(s * inv_size)
    r -= size * np.floor(r * inv_size)
    return s, r, cos_inc, inv_texel


def render_radiance(scene, atlas, rays, R_WC, origin):
    """Surface radiance (H, W) float32 seen by a camera at (R_WC, origin), albedo x texture, and the distance
    along each ray (H, W)."""
    origin = np.asarray(origin, float)
    t, face, d = cast(scene, rays, R_WC, origin)
    s, r, cos_inc, inv_texel = texture_coordinates(scene, t, face, d, origin, atlas.sizes[0])
    footprint = t * rays.pixel_angle / np.maximum(cos_inc, np.float32(0.05)) * inv_texel
    lod = np.clip(np.log2(np.maximum(footprint, 1e-6)), 0.0, atlas.levels - 1.0)
    base = np.minimum(lod.astype(np.int32), atlas.levels - 2) if atlas.levels > 1 else np.zeros_like(face)
    low = atlas.sample(s, r, base)
    if atlas.levels > 1:
        frac = (lod - base).astype(np.float32)
        low += frac * (atlas.sample(s, r, base + 1) - low)
    return low * np.take(scene.face_albedo.astype(np.float32), face), t
