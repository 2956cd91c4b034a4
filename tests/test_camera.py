"""Camera models: projection Jacobian vs central differences, project/unproject round trip with the real
EuRoC calibration, equidistant model, clear errors."""

import numpy as np
import pytest

from numdiff import central_jacobian
from slamlens.datasets.paths import shared_data_dir
from slamlens.io.calibration import read_euroc_camera_yaml
from slamlens.models import Camera

EUROC_CAM0 = [458.654, 457.296, 367.215, 248.375], [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]


@pytest.mark.parametrize(
    "model,coeffs",
    [("none", [0, 0, 0, 0]), ("radial-tangential", EUROC_CAM0[1]), ("equidistant", [0.01, -0.005, 0.002, -0.001])],
)
def test_projection_jacobian_matches_central_differences(model, coeffs, rng):
    cam = Camera(EUROC_CAM0[0], model, coeffs, 752, 480)
    for _ in range(30):
        p = np.array([rng.uniform(-1, 1), rng.uniform(-0.7, 0.7), rng.uniform(1.5, 6)])
        J = cam.project_jacobian(p)
        numeric = central_jacobian(lambda x: cam.project(x[None, :])[0][0], p)
        np.testing.assert_allclose(J, numeric, rtol=1e-6, atol=1e-6)


def test_round_trip_with_real_euroc_calibration():
    root = shared_data_dir(required=False)
    if root is None:
        pytest.skip("shared data not available")
    for cam_name in ("cam0", "cam1"):
        calib = read_euroc_camera_yaml(root / "euroc/V1_01_easy_head/mav0" / cam_name / "sensor.yaml")
        cam = calib.camera()
        u, v = np.meshgrid(np.linspace(5, 746, 25), np.linspace(5, 474, 17))
        uv = np.column_stack([u.ravel(), v.ravel()])
        rays = cam.unproject(uv)
        back, valid = cam.project(rays * 3.0)
        assert valid.all()
        np.testing.assert_allclose(back, uv, atol=1e-6)


def test_points_behind_the_camera_are_flagged_not_projected():
    cam = Camera(EUROC_CAM0[0], "radial-tangential", EUROC_CAM0[1], 752, 480)
    uv, valid = cam.project(np.array([[0.1, 0.2, -1.0], [0.1, 0.2, 2.0]]))
    assert list(valid) == [False, True]
    assert np.isnan(uv[0]).all() and np.isfinite(uv[1]).all()
    with pytest.raises(ValueError, match="not in front"):
        cam.project_jacobian(np.array([0.0, 0.0, -1.0]))


def test_bad_camera_parameters_are_clear_errors():
    with pytest.raises(ValueError, match="unknown distortion model 'fisheye62'"):
        Camera(EUROC_CAM0[0], "fisheye62", [0, 0, 0, 0], 752, 480)
    with pytest.raises(ValueError, match="focal lengths"):
        Camera([0, 1, 1, 1], "none", [0, 0, 0, 0], 752, 480)
