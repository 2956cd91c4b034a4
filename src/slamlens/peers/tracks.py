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
    """Point minimizing the summed squared distances to the rays ``origin + s direction`` (unit directions):
    ``sum_i (I - d_i d_i^T) x = sum_i (I - d_i d_i^T) c_i``."""
    origins, directions = np.asarray(origins, dtype=float), np.asarray(directions, dtype=float)
    A = len(directions) * np.eye(3) - directions.T @ directions
    b = origins.sum(axis=0) - directions.T @ np.einsum("ij,ij->i", directions, origins)
    return np.linalg.solve(A, b)


class TrackGate:
    """Decides when a buffered track becomes a landmark; ``T_BC``: camera extrinsics (4x4) per camera,
    ``focal``: (fx, fy) per camera, to state reprojection errors in pixels.

    A track's observations are handled as arrays (one numpy operation for all its rays), not one by one: the gate
    runs for every waiting track at every frame."""

    def __init__(self, T_BC, focal, settings):
        T_BC = [np.asarray(T, dtype=float) for T in T_BC]
        self.R_BC = np.array([T[:3, :3] for T in T_BC])  # (cameras, 3, 3)
        self.t_BC = np.array([T[:3, 3] for T in T_BC])  # (cameras, 3)
        self.focal = np.array([np.asarray(f, dtype=float) for f in focal])  # (cameras, 2)
        self.s = settings

    @staticmethod
    def _stack(observations, poses):
        """Arrays of the observations: R_WB (n, 3, 3), p_WB (n, 3), camera (n,), bearing (n, 3)."""
        R = np.array([poses[ob.frame][0] for ob in observations]).reshape(-1, 3, 3)
        p = np.array([poses[ob.frame][1] for ob in observations]).reshape(-1, 3)
        cameras = np.array([ob.camera for ob in observations], dtype=int)
        bearings = np.array([ob.bearing for ob in observations]).reshape(-1, 3)
        return R, p, cameras, bearings

    def _reprojection_px(self, point, R, p, cameras, bearings):
        """Largest pixel distance between an observation and the projection of ``point`` (world)."""
        body = np.einsum("nji,nj->ni", R, point - p)  # R_WB^T (point - p_WB)
        p_C = np.einsum("nji,nj->ni", self.R_BC[cameras], body - self.t_BC[cameras])
        pixels = (p_C[:, :2] / p_C[:, 2:] - bearings[:, :2]) * self.focal[cameras]
        return float(np.sqrt((pixels * pixels).sum(axis=1)).max()) if len(pixels) else 0.0

    def _rays(self, R, p, cameras, bearings):
        """World origins and unit directions of the observations' rays."""
        d = np.einsum("nij,nj->ni", R @ self.R_BC[cameras], bearings)
        origins = p + np.einsum("nij,nj->ni", R, self.t_BC[cameras])
        return origins, d / np.sqrt((d * d).sum(axis=1))[:, None]

    def try_point(self, observations, poses):
        """The triangulated world point if the track passes the gate, else None."""
        seen = [ob for ob in observations if ob.frame in poses]
        if len({ob.frame for ob in seen}) < self.s.min_track_length:
            return None
        stacked = self._stack(seen, poses)
        origins, directions = self._rays(*stacked)
        if len(origins) < 2 or max_parallax_deg(directions) < self.s.min_parallax_deg:
            return None
        try:
            point = triangulate_midpoint(origins, directions)
        except np.linalg.LinAlgError:
            return None
        depths = np.einsum("ij,ij->i", point - origins, directions)
        if depths.min() < self.s.min_depth_m or depths.max() > self.s.max_depth_m:
            return None
        if self._reprojection_px(point, *stacked) > self.s.max_reprojection_px:
            return None
        return point
