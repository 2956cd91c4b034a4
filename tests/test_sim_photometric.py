"""The photometric replay: geometry against the camera model, determinism, the EuRoC folder it writes."""

import hashlib
from dataclasses import replace

import numpy as np
import pytest

from slamlens.datasets.euroc import read_euroc
from slamlens.sim.euroc_calibration import euroc_cameras
from slamlens.sim.euroc_replay import ReplayConfig, builtin_trajectory
from slamlens.sim.image_replay import RenderConfig, SceneConfig, render_euroc_replay
from slamlens.sim.raycast import SceneRenderer, camera_pose
from slamlens.sim.render import CameraView
from slamlens.sim.textured_scene import TexturedScene
from slamlens.sim.textures import mipmaps

ROOM_LO, ROOM_HI = np.array([-4.0, -4.0, 0.0]), np.array([4.0, 4.0, 3.0])
# Body pose looking at the x+ wall: camera z (body z on EuRoC's rig) along world +x, image y down (world -z).
R_WB = np.array([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]])
P_WB = np.array([2.8, 0.3, 1.4])  # 1.2 m from the x+ wall: even corner rays meet it


def _room_only(texel_m=0.004, size=256):
    return TexturedScene(room_lo=ROOM_LO, room_hi=ROOM_HI, boxes_lo=np.zeros((0, 3)), boxes_hi=np.zeros((0, 3)),
                         face_offset=np.zeros((6, 2)), face_texel_m=np.full(6, texel_m), face_albedo=np.ones(6))


def _renderer(scene, texture, calibration):
    return SceneRenderer(scene, mipmaps(texture), [calibration])


@pytest.mark.parametrize("cam", [0, 1])
def test_every_hit_lies_on_its_face_and_projects_back_to_its_pixel(cam):
    calibration = euroc_cameras()[cam]
    boxes_lo, boxes_hi = np.array([[3.3, -0.4, 1.0], [3.1, 0.6, 0.0]]), np.array([[3.6, 0.3, 1.5], [3.5, 1.5, 0.9]])
    scene = replace(_room_only(), boxes_lo=boxes_lo, boxes_hi=boxes_hi, face_offset=np.zeros((18, 2)),
                    face_texel_m=np.full(18, 0.004), face_albedo=np.ones(18))  # fmt: skip
    renderer = _renderer(scene, np.full((8, 8), 0.5, np.float32), calibration)
    shape = (calibration.height, calibration.width)
    t, face = np.empty(shape, np.float32), np.empty(shape, np.int32)
    renderer.radiance(0, R_WB, P_WB, distance=t, face=face)
    assert (face >= 6).mean() > 0.05, "both boxes stand in view"
    R_WC, origin = camera_pose(R_WB, P_WB, calibration.T_BC)
    d = renderer.rays[0].directions.reshape(-1, 3).astype(float) @ R_WC.T
    points = origin + t.astype(float).reshape(-1, 1) * d
    # The camera frame from the feature replay's own pose code, then the C++ camera model's projection.
    points_C = CameraView(calibration).points_in_camera(R_WB, P_WB, points)
    uv, visible = calibration.camera().project(points_C)
    u, v = np.meshgrid(np.arange(calibration.width), np.arange(calibration.height))
    pixels = np.column_stack([u.ravel(), v.ravel()])
    assert visible.all()
    err = np.linalg.norm(uv[visible] - pixels[visible], axis=1)
    assert err.max() < 0.1, f"a rendered scene point lands {err.max():.3f} px from its projection"
    corners = (pixels[:, 0] < 20) & (pixels[:, 1] < 20) & visible
    assert corners.sum() > 300 and err[corners[visible]].max() < 0.1  # the most distorted pixels too
    # The hit is on the face it reports: its coordinate along the face's axis is the face's plane.
    face = face.ravel()
    axis, side = (face % 6) // 2, face % 2
    box = (face - 6) // 6
    lo = np.where(face[:, None] < 6, ROOM_LO, scene.boxes_lo[np.maximum(box, 0)])
    hi = np.where(face[:, None] < 6, ROOM_HI, scene.boxes_hi[np.maximum(box, 0)])
    plane = np.where(side == 1, hi[np.arange(face.size), axis], lo[np.arange(face.size), axis])
    assert np.abs(points[np.arange(face.size), axis] - plane).max() < 1e-3


@pytest.mark.parametrize("target", [(376.0, 240.0), (30.0, 25.0), (725.0, 455.0)])
def test_a_texture_dot_is_drawn_where_the_camera_model_projects_it(target):
    """A small Gaussian dot on the x+ wall, placed where pixel ``target``'s ray meets the wall (image centre and
    two strongly distorted corners), is rendered with its intensity centroid within 0.1 px of the camera model's
    projection of the dot's centre."""
    calibration = euroc_cameras()[0]
    texel_m = 0.004
    R_WC, origin = camera_pose(R_WB, P_WB, calibration.T_BC)
    ray_C = calibration.camera().unproject(np.array([target]))[0]
    ray_W = R_WC @ ray_C
    point = origin + (ROOM_HI[0] - origin[0]) / ray_W[0] * ray_W
    size = 256
    s0, r0 = np.mod(point[1] / texel_m, size), np.mod(-point[2] / texel_m, size)  # the x+ wall reads (y, -z)
    j, i = np.meshgrid(np.arange(size), np.arange(size))
    ds, dr = (j - s0 + size / 2) % size - size / 2, (i - r0 + size / 2) % size - size / 2
    texture = (0.2 + 0.8 * np.exp(-(ds**2 + dr**2) / (2 * 1.2**2))).astype(np.float32)
    image = _renderer(_room_only(texel_m, size), texture, calibration).radiance(0, R_WB, P_WB)
    expected, visible = CameraView(calibration, border=0.0).project(R_WB, P_WB, point[None])
    assert visible[0]
    cu, cv = np.rint(expected[0]).astype(int)
    win = image[cv - 7:cv + 8, cu - 7:cu + 8] - 0.2
    vv, uu = np.mgrid[cv - 7:cv + 8, cu - 7:cu + 8]
    centroid = np.array([(win * uu).sum(), (win * vv).sum()]) / win.sum()
    assert np.linalg.norm(centroid - expected[0]) < 0.1, (centroid, expected[0])


def test_mipmapping_keeps_a_far_fine_texture_from_aliasing():
    """A one-texel checkerboard seen at a footprint of several texels renders as its mean grey (prefiltered),
    not as the sampling pattern of the pixel grid."""
    size = 256
    checker = (np.indices((size, size)).sum(axis=0) % 2).astype(np.float32)
    calibration = euroc_cameras()[0]
    image = _renderer(_room_only(0.0005, size), checker, calibration).radiance(0, R_WB, P_WB)
    centre = image[200:280, 330:420]
    assert abs(centre.mean() - 0.5) < 0.02 and centre.std() < 0.05


def _render(tmp_path, name, seed, duration=0.5, **sensor):
    config = RenderConfig(replay=ReplayConfig(duration=duration), scene=SceneConfig(texture_size=512, clutter=6))
    config = replace(config, sensor=replace(config.sensor, **sensor))
    out = tmp_path / name
    render_euroc_replay(out, builtin_trajectory(duration + 0.5), seed=seed, config=config, progress=False)
    return out


def _digest(folder):
    h = hashlib.sha256()
    for path in sorted(p for p in folder.rglob("*") if p.is_file() and p.name != "render.yaml"):
        h.update(str(path.relative_to(folder)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def test_same_seed_same_bytes_and_a_folder_the_euroc_reader_takes(tmp_path):
    a = _render(tmp_path, "a", seed=4)
    b = _render(tmp_path, "b", seed=4)
    c = _render(tmp_path, "c", seed=5)
    assert _digest(a) == _digest(b)
    assert _digest(a) != _digest(c)
    from slamlens.sim.image_replay import RENDER_VERSION, rendered_by_this_version

    assert rendered_by_this_version(a) and not rendered_by_this_version(tmp_path)
    assert f"renderer_version: {RENDER_VERSION}" in (a / "render.yaml").read_text()
    seq = read_euroc(a)
    assert len(seq.images) == 11 and not seq.images.unpaired
    assert seq.groundtruth is not None and seq.groundtruth.b_g is not None
    assert len(seq.imu) == 101
    for cam, ref in zip(seq.cameras, euroc_cameras(), strict=True):
        np.testing.assert_allclose(cam.intrinsics, ref.intrinsics)
        np.testing.assert_allclose(cam.distortion, ref.distortion)
        np.testing.assert_allclose(cam.T_BC, ref.T_BC, atol=1e-11)
    import cv2

    image = cv2.imread(str(seq.images.left[3]), cv2.IMREAD_UNCHANGED)
    assert image.shape == (480, 752) and image.dtype == np.uint8 and 40 < image.mean() < 200 and image.std() > 15
    # The image is the ground truth's view: frame timestamps sit on the ground truth's samples.
    assert set(seq.images.t_ns) <= set(seq.groundtruth.t_ns)


def test_interrupted_render_leaves_no_folder(tmp_path, monkeypatch):
    import slamlens.sim.image_replay as image_replay

    calls = {"n": 0}
    real_expose = image_replay.expose

    def failing_expose(*args):
        calls["n"] += 1
        if calls["n"] > 5:
            raise KeyboardInterrupt
        return real_expose(*args)

    monkeypatch.setattr(image_replay, "expose", failing_expose)
    with pytest.raises(KeyboardInterrupt):
        _render(tmp_path, "cut", seed=0)
    assert not (tmp_path / "cut").exists()
    assert list(tmp_path.iterdir()) == []


def test_motion_blur_and_exposure_drift_change_the_images(tmp_path):
    sharp = _render(tmp_path, "sharp", seed=1, max_subframes=1, read_noise_dn=0.0,
                    electrons_per_dn=1e6, exposure_drift=0.0)  # fmt: skip
    blurred = _render(tmp_path, "blur", seed=1, exposure_ms=20.0, read_noise_dn=0.0,
                      electrons_per_dn=1e6, exposure_drift=0.0)  # fmt: skip
    import cv2

    a = cv2.imread(str(sorted((sharp / "mav0/cam0/data").iterdir())[1]), cv2.IMREAD_UNCHANGED).astype(float)
    b = cv2.imread(str(sorted((blurred / "mav0/cam0/data").iterdir())[1]), cv2.IMREAD_UNCHANGED).astype(float)
    sharpness = lambda im: np.abs(np.diff(im, axis=1)).mean()  # noqa: E731
    assert abs(a.mean() - b.mean()) < 3  # brightness is set per nominal exposure
    assert sharpness(b) < 0.8 * sharpness(a)  # 20 ms of a 1 m/s flight smears the texture


def test_render_config_yaml_rejects_unknown_settings(tmp_path):
    from slamlens.io.errors import InputFileError
    from slamlens.sim.image_replay import render_config_from_yaml

    good = tmp_path / "good.yaml"
    good.write_text("sensor:\n  vignetting: 3.0\nscene:\n  clutter: 4\n")
    config = render_config_from_yaml(good, ReplayConfig())
    assert config.sensor.vignetting == 3.0 and config.scene.clutter == 4
    bad = tmp_path / "bad.yaml"
    bad.write_text("sensor:\n  exposure: 3.0\n")
    with pytest.raises(InputFileError, match="exposure"):
        render_config_from_yaml(bad, ReplayConfig())


def test_lighting_change_darkens_the_later_frames():
    from slamlens.sim.photometry import SensorConfig, lighting

    config = SensorConfig(lighting_change_s=1.0, lighting_factor=0.5, lighting_ramp_s=2.0)
    assert lighting(config, 0.5) == 1.0 and lighting(config, 2.0) == pytest.approx(0.75)
    assert lighting(config, 5.0) == pytest.approx(0.5) and lighting(SensorConfig(), 5.0) == 1.0


def test_vignetting_darkens_the_corners_by_the_cosine_power():
    from slamlens.sim.photometry import SensorConfig, vignette
    from slamlens.sim.raycast import pixel_rays

    rays = pixel_rays(euroc_cameras()[0])
    falloff = vignette(SensorConfig(vignetting=3.0), rays)
    assert falloff.shape == (480, 752) and vignette(SensorConfig(), rays) is None
    assert falloff.max() > 0.9999 and falloff[0, 0] < 0.3  # cos^3 of the ~50 degree corner ray
    np.testing.assert_allclose(falloff, rays.directions[:, :, 2] ** 3.0, rtol=1e-6)


def test_a_ray_stops_at_the_first_box_face_or_the_wall():
    from slamlens.sim.raycast import box_room

    room = box_room(ROOM_LO, ROOM_HI, [[1.0, -0.5, 0.0]], [[2.0, 0.5, 2.0]])
    origin = np.array([0.0, 0.0, 1.0])
    t, face = room.cast(origin, np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]))
    np.testing.assert_allclose(t, [1.0, 4.0, 2.0], rtol=1e-6)
    assert face.tolist() == [6 + 0, 0, 5]  # the box's low-x face, the room's x- wall, the ceiling


def test_bad_render_input_is_refused_in_user_terms():
    calibration = euroc_cameras()[0]
    renderer = _renderer(_room_only(), np.full((8, 8), 0.5, np.float32), calibration)
    with pytest.raises(ValueError, match="outside the room"):
        renderer.radiance(0, R_WB, np.array([9.0, 0.0, 1.0]))
    with pytest.raises(ValueError, match="shape"):
        renderer.radiance(0, R_WB, P_WB, out=np.empty((10, 10), np.float32))
    with pytest.raises(TypeError):  # a float64 plane would be written through a silent copy
        renderer.radiance(0, R_WB, P_WB, out=np.empty((480, 752)))
    with pytest.raises(ValueError, match="powers of two"):
        SceneRenderer(_room_only(), [np.zeros((6, 6), np.float32)], [calibration])
