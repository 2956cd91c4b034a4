"""Small measurement streams for the GTSAM peer tests: P2's torus (noise-free or noisy, mono or stereo) and a
hovering platform whose landmark rays never diverge (the degenerate case the insertion gate exists for)."""

import dataclasses

import numpy as np

from slamlens import lie
from slamlens.io.calibration import CameraCalibration
from slamlens.io.initial_state import InitialState, write_initial_state
from slamlens.io.stream import Stream, StreamWriter
from slamlens.io.stream_calibration import StreamCalibration
from slamlens.models import ImuNoise
from slamlens.sim.torus import TorusConfig, simulate_torus

STEREO_BASELINE_M = 0.11  # EuRoC-like: the right camera sits 11 cm along the left camera's x axis


def true_prior(stream_dir, sigma):
    """Overwrite the stream's initial state with the exact first ground-truth state (sigmas kept)."""
    stream = Stream.open(stream_dir)
    gt = stream.groundtruth_states
    prior = InitialState(t_ns=int(gt.t_ns[0]), p=gt.p[0], q_wxyz=gt.q_wxyz[0], v=gt.v[0], b_g=gt.b_g[0],
                         b_a=gt.b_a[0], sigma=np.asarray(sigma, dtype=float))  # fmt: skip
    write_initial_state(stream.path / "initial_state.yaml", prior)


def torus(out, seed=1, duration=10.0, noise=True, exact_prior=False):
    """P2's torus for ``duration`` s; ``noise=False``: exact IMU and pixels; ``exact_prior``: start at the truth."""
    config = TorusConfig(duration=duration) if noise else TorusConfig(duration=duration, imu_noise=False,
                                                                       pixel_sigma=0.0)  # fmt: skip
    simulate_torus(out, seed=seed, config=config, progress=False)
    if exact_prior:
        true_prior(out, Stream.open(out).initial_state.sigma)
    return out


def with_right_camera(src, out):
    """A copy of the noise-free stream ``src`` with a right camera (T_C0C1 = baseline along x) whose pixels are
    the exact projections of the true landmarks (landmarks.csv) at the true poses."""
    stream = Stream.open(src)
    left = stream.calibration.cameras[0]
    T_C0C1 = np.eye(4)
    T_C0C1[0, 3] = STEREO_BASELINE_M
    right = dataclasses.replace(left, T_BC=left.T_BC @ T_C0C1)
    calibration = dataclasses.replace(stream.calibration, cameras=[left, right])
    ids, xyz = stream.landmarks
    points = dict(zip(ids.tolist(), xyz))
    gt = stream.groundtruth_states
    camera = right.camera()
    with StreamWriter(out, calibration, source="test: torus with a right camera", meta=stream.meta) as writer:
        writer.add_imu(stream.imu.t_ns, stream.imu.omega, stream.imu.accel)
        for frame in stream:
            k = int(np.searchsorted(gt.t_ns, frame.t_ns))
            T_WC = np.eye(4)
            T_WC[:3, :3], T_WC[:3, 3] = lie.quat_to_rot(gt.q_wxyz[k]), gt.p[k]
            T_CW = np.linalg.inv(T_WC @ right.T_BC)
            p_C = np.array([T_CW[:3, :3] @ points[int(i)] + T_CW[:3, 3] for i in frame.landmark_ids]).reshape(-1, 3)
            uv, valid = camera.project(p_C)
            uv[~np.asarray(valid, bool)] = np.nan
            writer.add_frame(frame.t_ns, frame.landmark_ids, frame.uv[:, 0], uv)
        writer.set_groundtruth(gt)
        writer.set_initial_state(stream.initial_state)
        writer.set_landmarks(ids, xyz)
    return out


def hover(out, seconds=3.0, pixel_sigma=1.0, seed=0):
    """A platform at rest (IMU: zero rate, specific force +g up) looking at a wall of points 5 m ahead."""
    rng = np.random.default_rng(seed)
    T_BC = np.eye(4)
    T_BC[:3, :3] = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])  # camera z = body x
    camera = CameraCalibration(np.array([450.0, 450.0, 376.0, 240.0]), "none", np.zeros(4), 752, 480, T_BC, 10.0)
    imu = ImuNoise(1.2e-3, 2e-5, 8e-3, 5.5e-5, rate_hz=100.0)
    calibration = StreamCalibration(cameras=[camera], imu=imu, pixel_sigma=pixel_sigma)
    points = np.column_stack([np.full(30, 5.0), rng.uniform(-2, 2, 30), rng.uniform(-1.5, 1.5, 30)])
    t_imu = np.arange(int(seconds * 100) + 1) * 10_000_000
    with StreamWriter(out, calibration, source="test: hovering platform") as writer:
        writer.add_imu(t_imu, np.zeros((t_imu.size, 3)), np.tile([0.0, 0.0, 9.81], (t_imu.size, 1)))
        cam = camera.camera()
        for t_ns in t_imu[::10]:
            p_C = (T_BC[:3, :3].T @ (points - T_BC[:3, 3]).T).T
            uv, _ = cam.project(p_C)
            writer.add_frame(t_ns, np.arange(points.shape[0]), uv + rng.normal(scale=pixel_sigma, size=uv.shape))
        writer.set_initial_state(InitialState(t_ns=0, p=np.zeros(3), q_wxyz=np.array([1.0, 0, 0, 0]), v=np.zeros(3),
                                              b_g=np.zeros(3), b_a=np.zeros(3),
                                              sigma=np.array([1e-3] * 3 + [0.05] * 3 + [1e-3] * 3 + [2e-3] * 3
                                                             + [2e-2] * 3)))  # fmt: skip
    return out


def without_observations(src, out, frames):
    """A copy of stream ``src`` in which the frames in ``frames`` (a range) see no landmark (IMU only)."""
    stream = Stream.open(src)
    with StreamWriter(out, stream.calibration, source="test: observation gap", meta=stream.meta) as writer:
        writer.add_imu(stream.imu.t_ns, stream.imu.omega, stream.imu.accel)
        for frame in stream:
            keep = slice(0, 0) if frame.index in frames else slice(None)
            writer.add_frame(frame.t_ns, frame.landmark_ids[keep], frame.uv[keep])
        writer.set_groundtruth(stream.groundtruth_states)
        if stream.initial_state is not None:
            writer.set_initial_state(stream.initial_state)
    return out
