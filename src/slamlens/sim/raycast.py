"""Ray casting a :class:`~slamlens.sim.textured_scene.TexturedScene` through calibrated cameras: the C++ renderer
of ``cpp/slamlens/sim`` (``slamlens._core.sim``), one call per image.

Each pixel's ray is the C++ camera model's ``unproject`` of the pixel centre (pinhole + radial-tangential of
``sensor.yaml``, the model the front end undistorts with), computed once per camera
(``cpp/slamlens/sim/pixel_rays.hpp``); the renderer never evaluates a distortion model of its own, so a scene
point projected by ``Camera.project`` lands where the renderer draws it (up to the model's own project/unproject
round trip).

Per image and pixel (``cpp/slamlens/sim/render_view.hpp``): the ray rotated into the world, its exit from the
room (the camera is inside it), its entry into each clutter box whose view cone covers the pixel (slab test), the
nearest hit; then trilinear mipmapping: the level from the pixel's footprint on the surface, ``distance *
pixel_angle / cos(incidence)`` in texels (the major axis of the footprint ellipse, so slanted and distant surfaces
are low-passed instead of aliasing), bilinear within the two nearest levels of the periodic texture, blended.
"""

import numpy as np

from slamlens import _core


def pixel_rays(calibration):
    """The unit ray of every pixel centre of a camera calibration (``directions`` (H, W, 3) and ``pixel_angle``
    (H, W), float32 views)."""
    return _core.sim.PixelRays(calibration.camera())


def camera_pose(R_WB, p_WB, T_BC):
    """(R_WC, centre of the camera in W) of body pose (R_WB, p_WB)."""
    return R_WB @ T_BC[:3, :3], p_WB + R_WB @ T_BC[:3, 3]


def box_room(room_lo, room_hi, boxes_lo, boxes_hi):
    """The scene geometry: a room with solid boxes (``boxes_lo``/``boxes_hi`` (B, 3), B may be 0). Its
    ``cast(origin, directions)`` gives the nearest hit (distance, face id) of unit world rays (N, 3)."""
    return _core.sim.BoxRoom(np.asarray(room_lo, float), np.asarray(room_hi, float),
                             np.reshape(np.asarray(boxes_lo, float), (-1, 3)),
                             np.reshape(np.asarray(boxes_hi, float), (-1, 3)))  # fmt: skip


class SceneRenderer:
    """A textured scene with its texture's mipmap chain (finest first), and the pixel rays of each camera."""

    def __init__(self, scene, levels, cameras):
        self.scene, self.cameras = scene, cameras
        self.room = box_room(scene.room_lo, scene.room_hi, scene.boxes_lo, scene.boxes_hi)
        self.faces = _core.sim.FaceTextures([np.ascontiguousarray(level, np.float32) for level in levels],
                                            scene.face_offset, scene.face_texel_m, scene.face_albedo)  # fmt: skip
        self.rays = [pixel_rays(cam) for cam in cameras]

    def radiance(self, cam, R_WB, p_WB, out=None, accumulate=False, distance=None, face=None):
        """Surface radiance (H, W) float32, albedo x texture, seen by camera ``cam`` at body pose (R_WB, p_WB):
        written into ``out`` (or a new plane), added to it with ``accumulate``. ``distance`` (float32) and ``face``
        (int32) planes, when given, receive the distance along each unit ray to its hit and the face id hit."""
        R_WC, origin = camera_pose(R_WB, p_WB, self.cameras[cam].T_BC)
        rays = self.rays[cam]
        if out is None:
            out = np.empty((rays.height, rays.width), np.float32)
        _core.sim.render_view(self.room, self.faces, rays, R_WC, origin, out, distance, face, accumulate)
        return out
