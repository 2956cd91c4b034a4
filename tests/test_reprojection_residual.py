"""Reprojection residual blocks: Jacobians vs central differences for every landmark model, body kind, chart and
mono/stereo; zero at the true point; false behind the camera; the EuRoC stereo rig. (The camera model itself,
its Jacobian and the EuRoC round trip, is tested in test_camera.py.)"""

import itertools

import numpy as np
import pytest

from euroc_head import stereo_rig
from slamlens.lie import so3_exp
from slamlens.cost import nav_state_storage, pose_storage
from slamlens.models import ReprojectionResidual

CHARTS = ["traditional_global", "traditional_local", "right_invariant"]
BODY_KINDS = ["nav_state", "pose"]
FLAT = "traditional_global"  # landmark charts are additive


@pytest.fixture(scope="module")
def rig():
    return stereo_rig()


def body_storage(kind, R, p, v=(0.3, -0.2, 0.1)):
    return nav_state_storage(R, v, p) if kind == "nav_state" else pose_storage(R, p)


def to_camera(T_WB, T_BC, p_W):
    T_WC = T_WB @ T_BC
    return T_WC[:3, :3].T @ (p_W - T_WC[:3, 3])


def pixels(rig, cameras, T_WB, p_W):
    out = []
    for cam, T_BC in cameras:
        uv, ok = cam.project(to_camera(T_WB, T_BC, p_W)[None, :])
        assert ok[0]
        out.append(uv[0])
    return np.array(out)


def homogeneous(R, p):
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


@pytest.fixture(scope="module")
def scene(rig):
    """Observer and anchor bodies looking (camera z is body x for EuRoC) at a point 4 m ahead."""
    R_obs, p_obs = so3_exp([0.05, -0.1, 0.2]), np.array([0.3, -0.2, 1.0])
    R_anc, p_anc = so3_exp([-0.05, 0.08, 0.1]), np.array([0.0, 0.1, 1.1])
    T_obs, T_anc = homogeneous(R_obs, p_obs), homogeneous(R_anc, p_anc)
    p_A = np.array([0.3, -0.2, 4.0])  # in the anchor (left) camera
    T_WA = T_anc @ rig.T_BC_left
    p_W = T_WA[:3, :3] @ p_A + T_WA[:3, 3]
    return dict(R_obs=R_obs, p_obs=p_obs, T_obs=T_obs, R_anc=R_anc, p_anc=p_anc, T_anc=T_anc, p_W=p_W,
                inv_depth=np.array([p_A[0] / p_A[2], p_A[1] / p_A[2], 1.0 / p_A[2]]))


def make_block(rig, scene, landmark, body_kind, stereo, offset_px=0.0):
    cams = [(rig.left, rig.T_BC_left), (rig.right, rig.T_BC_right)][: 2 if stereo else 1]
    T_view = scene["T_anc"] if landmark == "inverse_depth_anchor_body" else scene["T_obs"]
    uv = pixels(rig, cams, T_view, scene["p_W"]) + offset_px
    block = ReprojectionResidual(landmark, body_kind, [c for c, _ in cams], [T for _, T in cams], uv, 0.7,
                                 rig.T_BC_left)
    obs = body_storage(body_kind, scene["R_obs"], scene["p_obs"])
    anc = body_storage(body_kind, scene["R_anc"], scene["p_anc"])
    values = {"world_point": [obs, scene["p_W"]], "inverse_depth": [obs, anc, scene["inv_depth"]],
              "inverse_depth_anchor_body": [scene["inv_depth"]]}[landmark]
    return block, values


LANDMARKS = ["world_point", "inverse_depth", "inverse_depth_anchor_body"]


@pytest.mark.parametrize("landmark,body_kind,chart,stereo",
                         list(itertools.product(LANDMARKS, BODY_KINDS, CHARTS, [False, True])))
def test_jacobians_match_numerical(rig, scene, landmark, body_kind, chart, stereo):
    block, values = make_block(rig, scene, landmark, body_kind, stereo, offset_px=3.0)
    charts = [chart if len(v) in (12, 15) else FLAT for v in values]
    r, analytic = block.evaluate(values, charts)
    assert r.shape == (4 if stereo else 2,)
    assert np.abs(r).max() > 1.0  # the offset measurement makes the residual non-zero
    for k, (a, n) in enumerate(zip(analytic, block.numerical_jacobians(values, charts, 1e-6))):
        # Pixel residuals / 0.7 px, Jacobian entries up to ~1e3; eps = 1e-6 central differences are good to
        # ~1e-7 relative here (truncation eps^2 |r'''|, round-off 1e-16 |r| / eps).
        assert np.abs(a - n).max() < 1e-6 * max(np.abs(n).max(), 1.0), f"variable {k}"


@pytest.mark.parametrize("landmark", LANDMARKS)
def test_zero_at_true_point(rig, scene, landmark):
    block, values = make_block(rig, scene, landmark, "nav_state", True)
    r, _ = block.evaluate(values, [FLAT] * len(values))
    assert np.abs(r).max() < 1e-9


def test_false_behind_camera(rig, scene):
    block, values = make_block(rig, scene, "world_point", "pose", False)
    T_WC = scene["T_obs"] @ rig.T_BC_left
    behind = T_WC[:3, :3] @ np.array([0.1, 0.0, -3.0]) + T_WC[:3, 3]
    assert block.is_valid(values, [FLAT, FLAT])
    assert not block.is_valid([values[0], behind], [FLAT, FLAT])
    block_id, values_id = make_block(rig, scene, "inverse_depth", "pose", False)
    assert not block_id.is_valid(values_id[:2] + [np.array([0.1, 0.0, -0.2])], [FLAT] * 3)


def test_inverse_depth_at_infinity_is_finite(rig, scene):
    """rho = 0 is a point at infinity: defined, and its projection depends on rotation only."""
    block, values = make_block(rig, scene, "inverse_depth", "nav_state", True)
    at_inf = values[:2] + [np.array([0.1, -0.05, 0.0])]
    r, J = block.evaluate(at_inf, [FLAT] * 3)
    assert np.all(np.isfinite(r))
    np.testing.assert_allclose(J[0][:, 6:9], 0.0, atol=1e-12)  # no dependence on the observer's position


def test_euroc_stereo_rig(rig):
    assert rig.baseline == pytest.approx(0.110, abs=1e-3)  # EuRoC's stereo baseline is 11 cm
    np.testing.assert_allclose(rig.T_left_right, np.linalg.inv(rig.T_BC_left) @ rig.T_BC_right, atol=1e-12)
