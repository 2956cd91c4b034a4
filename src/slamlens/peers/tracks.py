"""Landmark tracks of the peers: buffer observations until a track is long enough and its rays diverge
enough to triangulate well, then hand the landmark to the graph.

Why gate: a landmark inserted from two nearly parallel rays has an almost unconstrained depth, and GTSAM's
ISAM2-based smoothers throw IndeterminantLinearSystemException on it (DESIGN.md Sec. 7; P2, "RI-FLS variants").
A track enters the graph when it has ``min_track_length`` observations, the largest angle between two of its
rays is at least ``min_parallax_deg``, the midpoint triangulation lies between ``min_depth_m`` and
``max_depth_m`` in front of every camera that saw it, and it reprojects within ``max_reprojection_px`` of every
observation (a track holding a front-end mismatch is kept out rather than pulling the poses).
"""

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Observation:
    frame: int  # frame index (its pose key)
    t: float  # seconds since the stream start
    camera: int  # 0 left, 1 right
    uv: np.ndarray  # (2,) undistorted pixel in the camera's ideal pinhole K
    bearing: np.ndarray  # (3,) normalized image coordinates (x, y, 1) in the camera frame


@dataclass
class Track:
    pending: list = field(default_factory=list)  # observations not yet in the graph
    key: int | None = None  # GTSAM key once inserted (reset when a fixed-lag smoother marginalizes it)


def max_parallax_deg(directions):
    """Largest angle [deg] between any two of the unit vectors ``directions`` (N, 3)."""
    if len(directions) < 2:
        return 0.0
    cos = np.clip(directions @ directions.T, -1.0, 1.0)
    return float(np.degrees(np.arccos(cos.min())))


def triangulate_midpoint(origins, directions):
    """Point minimizing the summed squared distances to the rays ``origin + s direction`` (unit directions)."""
    A = np.zeros((3, 3))
    b = np.zeros(3)
    for c, d in zip(origins, directions):
        P = np.eye(3) - np.outer(d, d)
        A += P
        b += P @ c
    return np.linalg.solve(A, b)


class TrackGate:
    """Decides when a buffered track becomes a landmark; ``T_BC``: camera extrinsics (4x4) per camera,
    ``focal``: (fx, fy) per camera, to state reprojection errors in pixels."""

    def __init__(self, T_BC, focal, settings):
        self.T_BC = [np.asarray(T, dtype=float) for T in T_BC]
        self.focal = [np.asarray(f, dtype=float) for f in focal]
        self.s = settings

    def reprojection_px(self, point, observations, poses):
        """Largest pixel distance between an observation and the projection of ``point`` (world)."""
        worst = 0.0
        for ob in observations:
            R_WB, p_WB = poses[ob.frame]
            T = self.T_BC[ob.camera]
            p_C = T[:3, :3].T @ (R_WB.T @ (point - p_WB) - T[:3, 3])
            worst = max(worst, float(np.linalg.norm((p_C[:2] / p_C[2] - ob.bearing[:2]) * self.focal[ob.camera])))
        return worst

    def rays(self, observations, poses):
        """World origins and unit directions of the observations whose frame has a pose in ``poses``."""
        origins, directions = [], []
        for ob in observations:
            if ob.frame not in poses:
                continue
            R_WB, p_WB = poses[ob.frame]
            T = self.T_BC[ob.camera]
            d = R_WB @ T[:3, :3] @ ob.bearing
            origins.append(p_WB + R_WB @ T[:3, 3])
            directions.append(d / np.linalg.norm(d))
        return np.asarray(origins).reshape(-1, 3), np.asarray(directions).reshape(-1, 3)

    def try_point(self, observations, poses):
        """The triangulated world point if the track passes the gate, else None."""
        if len({ob.frame for ob in observations if ob.frame in poses}) < self.s.min_track_length:
            return None
        origins, directions = self.rays(observations, poses)
        if len(origins) < 2 or max_parallax_deg(directions) < self.s.min_parallax_deg:
            return None
        try:
            point = triangulate_midpoint(origins, directions)
        except np.linalg.LinAlgError:
            return None
        depths = np.einsum("ij,ij->i", point - origins, directions)
        if depths.min() < self.s.min_depth_m or depths.max() > self.s.max_depth_m:
            return None
        seen = [ob for ob in observations if ob.frame in poses]
        if self.reprojection_px(point, seen, poses) > self.s.max_reprojection_px:
            return None
        return point
