"""Camera model: project Jacobian vs central differences and unproject round trip, both distortion models."""

import numpy as np
import pytest

from slamlens.datasets.paths import shared_data_dir
from slamlens.io.calibration import read_euroc_camera_yaml
from slamlens.models import Camera

EUROC_CAM0 = shared_data_dir() / "euroc" / "V1_01_easy_head" / "mav0" / "cam0" / "sensor.yaml"


def cameras():
    euroc = read_euroc_camera_yaml(EUROC_CAM0).camera()
    # Kalibr-style equidistant coefficients of a wide lens (T265-like).
    fisheye = Camera(np.array([285.0, 286.0, 424.0, 400.0]), "equidistant",
                     np.array([-0.0053, 0.0417, -0.0389, 0.0066]), 848, 800)
    return {"radial-tangential": euroc, "equidistant": fisheye}


@pytest.mark.parametrize("model", ["radial-tangential", "equidistant"])
def test_project_jacobian_matches_numerical(model):
    cam = cameras()[model]
    rng = np.random.default_rng(0)
    for _ in range(20):
        p = np.array([rng.uniform(-1, 1), rng.uniform(-0.8, 0.8), rng.uniform(1.0, 4.0)])
        J = cam.project_jacobian(p)
        eps = 1e-6
        num = np.zeros((2, 3))
        for k in range(3):
            d = np.zeros(3)
            d[k] = eps
            plus, _ = cam.project((p + d)[None, :])
            minus, _ = cam.project((p - d)[None, :])
            num[:, k] = (plus[0] - minus[0]) / (2 * eps)
        # Pixels ~ 1e2-1e3, eps 1e-6: central differences good to ~1e-7 px per unit.
        np.testing.assert_allclose(J, num, atol=1e-5 * np.abs(num).max())


@pytest.mark.parametrize("model", ["radial-tangential", "equidistant"])
def test_unproject_round_trip(model):
    cam = cameras()[model]
    u, v = np.meshgrid(np.linspace(20, cam.width - 21, 10), np.linspace(20, cam.height - 21, 8))
    uv = np.stack([u.ravel(), v.ravel()], axis=1)
    # Rays are (x, y, 1): keep pixels within ~75 degrees of the axis (the fisheye corners see beyond 90).
    center = cam.intrinsics[2:]
    uv = uv[np.linalg.norm((uv - center) / cam.intrinsics[:2], axis=1) < 1.3]
    assert len(uv) > 20
    back, ok = cam.project(cam.unproject(uv) * 2.5)
    assert ok.all()
    np.testing.assert_allclose(back, uv, atol=1e-6)
