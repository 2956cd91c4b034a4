"""A run's landmarks for viewing (``slamlens run --record-landmarks`` writes them as the run's ``landmarks.csv``).

The C++ engine keeps its landmark estimates inside its window and does not hand them out, so these are placed
from what the run wrote: each track's stereo pair at its first frame with a stereo observation, triangulated in
the left camera (C++ ``triangulate_stereo``, all of a frame's pairs in one call, as the front end does) and
moved into the world with that frame's estimated body pose and T_BC0. Tracks without a stereo observation, or
triangulated outside ``[min_depth, max_depth]`` in either camera, are left out.
"""

from pathlib import Path

import numpy as np

from slamlens import lie
from slamlens.io.calibration import stereo_rig
from slamlens.io.run_output import STATES_FILE
from slamlens.io.landmarks import write_landmarks_csv
from slamlens.io.states import read_states_csv
from slamlens.io.stream import Stream
from slamlens.models import triangulate_stereo_matches

LANDMARKS_FILE = "landmarks.csv"


def place_landmarks(stream_dir, run_dir, min_depth=0.1, max_depth=40.0):
    """``(ids, points_W)`` of the run's stream tracks, placed with the run's estimated poses."""
    stream = Stream.open(stream_dir)
    if not stream.calibration.stereo:
        raise ValueError(f"{stream_dir}: landmarks are placed by stereo triangulation; this stream is mono")
    rig = stereo_rig(*stream.calibration.cameras)
    states = read_states_csv(Path(run_dir) / STATES_FILE)
    index = {int(t): k for k, t in enumerate(states.t_ns)}
    T_BC0 = stream.calibration.cameras[0].T_BC
    ids, points = [], []
    placed = set()
    for frame in stream:
        k = index.get(int(frame.t_ns))
        if k is None:
            continue
        new = frame.seen[:, :2].all(axis=1) & ~np.isin(frame.landmark_ids, list(placed))
        if not new.any():
            continue
        p_C, status = triangulate_stereo_matches(rig, frame.uv[new, 0], frame.uv[new, 1], min_parallax_deg=0.0,
                                                 min_depth=min_depth, max_depth=max_depth, max_reprojection_px=np.inf)
        ok = np.array([s == "ok" for s in status], dtype=bool).reshape(-1)
        R_WB = lie.quat_to_rot(states.q_wxyz[k])
        p_B = p_C[ok] @ T_BC0[:3, :3].T + T_BC0[:3, 3]
        points.append(p_B @ R_WB.T + states.p[k])
        ids.append(frame.landmark_ids[new][ok])
        placed.update(frame.landmark_ids[new].tolist())
    if not ids:
        return np.empty(0, dtype=np.int64), np.empty((0, 3))
    ids, points = np.concatenate(ids), np.concatenate(points)
    order = np.argsort(ids)
    return ids[order], points[order]


def record_landmarks(stream_dir, run_dir):
    """Write the run's ``landmarks.csv``; returns how many landmarks it holds."""
    ids, points = place_landmarks(stream_dir, run_dir)
    write_landmarks_csv(Path(run_dir) / LANDMARKS_FILE, ids, points)
    return ids.size
