"""The start of a stream without initial_state.yaml (frontend/initialization.py): initialization in motion on the
noise-free stereo torus against its truth, and the refusal when the first second cannot be used."""

import numpy as np
import pytest

from peer_streams import torus, with_right_camera, without_observations
from slamlens import lie
from slamlens.frontend.initialization import start_for_stream
from slamlens.io.stream import Stream


@pytest.fixture(scope="module")
def stereo_torus(tmp_path_factory):
    """3 s of P2's torus, exact IMU and pixels, a right camera, no initial state: a start in motion at 2.5 m/s."""
    root = tmp_path_factory.mktemp("torus")
    out = with_right_camera(torus(root / "mono", seed=1, duration=3.0, noise=False), root / "stereo")
    (out / "initial_state.yaml").unlink()
    return out


def test_initialization_in_motion_recovers_velocity_tilt_and_gyro_bias(stereo_torus):
    """Exact data: what is left is the accelerometer bias the alignment does not estimate, which tilts gravity
    by |b_a x up| / g (0.19 deg here). Measured: tilt 0.17 deg, velocity 5.8 mm/s, gyro bias 3.5e-6 rad/s off."""
    stream = Stream.open(stereo_torus)
    start = start_for_stream(stream, 0.0)
    assert start.source.startswith("initialization in motion")
    truth = stream.groundtruth_states
    R = lie.quat_to_rot(truth.q_wxyz[0])
    up_true, up = R.T @ [0.0, 0.0, 1.0], start.R.T @ [0.0, 0.0, 1.0]
    tilt = np.arccos(np.clip(up_true @ up, -1.0, 1.0))
    bias_tilt = np.linalg.norm(np.cross(truth.b_a[0], up_true)) / 9.81
    assert abs(tilt - bias_tilt) < np.radians(0.05)
    assert np.linalg.norm(start.R.T @ start.v - R.T @ truth.v[0]) < 0.01  # body frame: free of the yaw gauge
    assert np.linalg.norm(start.bias[:3] - truth.b_g[0]) < 1e-4
    sigma = np.sqrt(np.diag(start.covariance))
    assert sigma[0] > tilt and sigma[3] > 0.01  # the prior covers the error


def test_a_first_second_without_landmarks_is_refused_naming_frame_and_seconds(stereo_torus, tmp_path):
    blind = without_observations(stereo_torus, tmp_path / "blind", range(0, 3))
    with pytest.raises(ValueError, match=r"cannot initialize from the first 1 s \(t = 0\.00-1\.00 s\): not at rest "
                       r"\(static initialization: .*\), and no initialization in motion: stereo odometry cannot start "
                       r"at frame 0 \(t = 0\.00 s\): 0 stereo landmarks triangulated"):  # fmt: skip
        start_for_stream(Stream.open(blind), 0.0)
