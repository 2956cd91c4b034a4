"""Pieces of the GTSAM peers: the IMU interval integration (half-step attitude) and the landmark insertion gate."""

import numpy as np
import pytest

from peer_streams import torus
from slamlens import lie
from slamlens.io.stream import Stream
from slamlens.peers.imu import ImuIntervals, combined_params
from slamlens.peers.settings import PeerSettings
from slamlens.peers.tracks import Observation, TrackGate, max_parallax_deg, triangulate_midpoint

gtsam = pytest.importorskip("gtsam")


def test_frame_intervals_predict_the_true_state(tmp_path):
    stream = Stream.open(torus(tmp_path / "s", duration=3.0, noise=False))
    gt = stream.groundtruth_states
    imu = ImuIntervals(gtsam, combined_params(gtsam, stream.calibration, PeerSettings()))
    worst = np.zeros(3)
    previous = None
    for frame in stream:
        k = int(np.searchsorted(gt.t_ns, frame.t_ns))
        state = gtsam.NavState(gtsam.Rot3(lie.quat_to_rot(gt.q_wxyz[k])), gt.p[k], gt.v[k])
        bias = gtsam.imuBias.ConstantBias(gt.b_a[k], gt.b_g[k])
        if previous is None:
            imu.remember(frame.imu)
        else:
            predicted = imu.integrate(frame.imu, previous[0], frame.t_ns, previous[2]).predict(previous[1], previous[2])
            rotation = gtsam.Rot3.Logmap(predicted.attitude().between(state.attitude()))
            worst = np.maximum(worst, [np.linalg.norm(predicted.position() - state.position()),
                                       np.linalg.norm(predicted.velocity() - state.velocity()),
                                       np.linalg.norm(rotation)])  # fmt: skip
        previous = (frame.t_ns, state, bias)
    # Measured over 0.1 s frame intervals: 4.5e-6 m, 1.2e-5 m/s, 6e-7 rad (midpoint readings, second order);
    # without the half-step attitude the velocity is off by 2.6e-3 m/s, holding the start reading 2.7e-3 m/s.
    assert worst[0] < 2e-5
    assert worst[1] < 5e-5
    assert worst[2] < 5e-6


def test_parallax_and_midpoint_triangulation(rng):
    point = np.array([1.0, 2.0, 8.0])
    origins = rng.normal(size=(4, 3))
    directions = (point - origins) / np.linalg.norm(point - origins, axis=1, keepdims=True)
    np.testing.assert_allclose(triangulate_midpoint(origins, directions), point, atol=1e-9)
    assert max_parallax_deg(np.array([[1.0, 0, 0], [0, 1.0, 0], [np.sqrt(0.5), np.sqrt(0.5), 0]])) == pytest.approx(90)
    assert max_parallax_deg(directions[:1]) == 0.0


def test_gate_waits_for_track_length_and_parallax():
    settings = PeerSettings.from_dict({"min_track_length": 3, "min_parallax_deg": 2.0})
    gate = TrackGate([np.eye(4)], [(400.0, 400.0)], settings)
    point = np.array([0.0, 0.0, 10.0])  # 10 m ahead of cameras looking along +z (T_BC = I, R_WB = I)

    def observation(frame, x):
        bearing = np.array([(point[0] - x) / point[2], point[1] / point[2], 1.0])
        return Observation(frame, 0.1 * frame, 0, np.zeros(2), bearing)

    wide = {k: (np.eye(3), np.array([0.2 * k, 0.0, 0.0])) for k in range(3)}  # 0.4 m baseline: 2.3 deg
    narrow = {k: (np.eye(3), np.array([0.01 * k, 0.0, 0.0])) for k in range(3)}  # 0.1 deg
    obs = lambda poses: [observation(k, poses[k][1][0]) for k in poses]  # noqa: E731
    np.testing.assert_allclose(gate.try_point(obs(wide), wide), point, atol=1e-9)
    assert gate.try_point(obs(wide)[:2], dict(list(wide.items())[:2])) is None  # too short
    assert gate.try_point(obs(narrow), narrow) is None  # too little parallax
    mismatch = obs(wide)
    mismatch[1].bearing = mismatch[1].bearing + [0.02, 0.0, 0.0]  # 8 px off at f = 400 px
    assert gate.try_point(mismatch, wide) is None
    mismatch[1].bearing[0] -= 0.015  # 2 px off: accepted, the point moves slightly
    assert np.linalg.norm(gate.try_point(mismatch, wide) - point) < 0.5
