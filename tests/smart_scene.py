"""Smart reprojection residuals on the simulated states of imu_motion.py with the real EuRoC rig: a landmark in
front of the cameras, seen by each state mono (left) or stereo, with optional pixel noise."""

import numpy as np

from euroc_head import stereo_rig
from imu_motion import ConstantRateMotion
from slamlens.lie import so3_exp
from slamlens.cost import split_nav_state
from slamlens.models import SmartReprojectionResidual, make_gate

# Loose gate: these tests exercise the algebra, not the gating (what a window keeps at every evaluation).
EVALUATION_GATE = dict(min_parallax_deg=0.0, min_depth=0.01, max_depth=1e4, max_reprojection_px=1e3)


def motion():
    return ConstantRateMotion(R0=so3_exp([0.1, -0.05, 0.3]), v0=(0.8, 0.3, 0.1), omega=(0.4, -0.3, 0.6),
                              accel_world=(0.5, -0.4, 0.3))


def body_matrix(nav):
    R, _, p = split_nav_state(nav)
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def point_ahead(nav, rig, p_C):
    """World point at p_C in the left camera of a body state."""
    T_WC = body_matrix(nav) @ rig.T_BC_left
    return T_WC[:3, :3] @ np.asarray(p_C, float) + T_WC[:3, 3]


def pixels(rig, nav, p_W, stereo):
    cams = [(rig.left, rig.T_BC_left), (rig.right, rig.T_BC_right)][: 2 if stereo else 1]
    out = []
    for cam, T_BC in cams:
        T_WC = body_matrix(nav) @ T_BC
        uv, ok = cam.project((T_WC[:3, :3].T @ (p_W - T_WC[:3, 3]))[None, :])
        assert ok[0]
        out.append(uv[0])
    return [c for c, _ in cams], [T for _, T in cams], np.array(out)


def smart_block(rig, states, p_W, stereo_flags, noise_px=0.0, rng=None, sigma_px=1.0, gate=None):
    """A SmartReprojectionResidual over `states` (NavState storages) observing p_W, view k stereo if
    stereo_flags[k]; pixels offset by N(0, noise_px^2). Returns (block, views), views[k] = (cameras, T_BC, uv)."""
    views = []
    for nav, stereo in zip(states, stereo_flags):
        cams, T_BC, uv = pixels(rig, nav, p_W, stereo)
        if noise_px > 0.0:
            uv = uv + rng.normal(0.0, noise_px, uv.shape)
        views.append((cams, T_BC, uv))
    gate = make_gate(**{**EVALUATION_GATE, **(gate or {})})
    return SmartReprojectionResidual("nav_state", views, sigma_px, gate), views


__all__ = ["stereo_rig", "motion", "body_matrix", "point_ahead", "pixels", "smart_block", "EVALUATION_GATE"]
