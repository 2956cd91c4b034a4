"""Sensor models (C++ ``cpp/slamlens/models`` and the residual blocks of ``cpp/slamlens/cost``).

Cameras, stereo rig, Forster IMU preintegration, IMU, reprojection and smart reprojection residual blocks,
triangulation.
Variables are passed to residual blocks as their raw storage (``cost/variable_kind.hpp``); the ``cost`` module's
``nav_state_storage`` and ``pose_storage`` build it from matrices.
"""

import numpy as np

from slamlens import _core


class Camera(_core.models.Camera):
    """Pinhole camera; ``Camera(intrinsics=(fx, fy, cx, cy), distortion_model, distortion, width, height)``.

    Accepts any array-like for the vectors; ``project(N x 3)`` returns ``(N x 2 pixels, N valid flags)``.
    """

    def __init__(self, intrinsics, distortion_model, distortion, width, height):
        super().__init__(np.asarray(intrinsics, dtype=float), str(distortion_model),
                         np.asarray(distortion, dtype=float), int(width), int(height))  # fmt: skip

    def project(self, points_C):
        return super().project(np.ascontiguousarray(points_C, dtype=float).reshape(-1, 3))

    def unproject(self, uv):
        return super().unproject(np.ascontiguousarray(uv, dtype=float).reshape(-1, 2))

    def project_jacobian(self, point_C):
        return super().project_jacobian(np.asarray(point_C, dtype=float))


class ImuNoise(_core.models.ImuNoise):
    """Continuous-time IMU noise densities (EuRoC ``imu0/sensor.yaml`` names and units; P2 Table 1 values fit too)
    and the IMU's sample rate ``rate_hz``, which EuRoC's sensor.yaml and the stream carry next to them.

    The C++ ``models::ImuNoise`` (discretized as P2 Table 1 does, ``models/imu_noise.hpp``) that the
    preintegration takes; zero densities describe a noise-free simulation.
    """

    FIELDS = ("gyroscope_noise_density", "gyroscope_random_walk", "accelerometer_noise_density",
              "accelerometer_random_walk", "rate_hz")  # fmt: skip

    def __init__(self, gyroscope_noise_density, gyroscope_random_walk=0.0, accelerometer_noise_density=0.0,
                 accelerometer_random_walk=0.0, rate_hz=200.0):  # fmt: skip
        super().__init__(gyroscope_noise_density=float(gyroscope_noise_density),
                         accelerometer_noise_density=float(accelerometer_noise_density),
                         gyroscope_random_walk=float(gyroscope_random_walk),
                         accelerometer_random_walk=float(accelerometer_random_walk))  # fmt: skip
        self.rate_hz = float(rate_hz)

    def as_dict(self):
        """The five fields by name, in ``FIELDS`` order."""
        return {name: getattr(self, name) for name in self.FIELDS}

    def __eq__(self, other):
        return isinstance(other, ImuNoise) and self.as_dict() == other.as_dict()

    __hash__ = None

    def __repr__(self):
        return "ImuNoise(" + ", ".join(f"{k}={v!r}" for k, v in self.as_dict().items()) + ")"

    def __reduce__(self):
        return ImuNoise, tuple(self.as_dict().values())


ImuPreintegration = _core.models.ImuPreintegration
ImuResidual = _core.models.ImuResidual
StereoRig = _core.models.StereoRig
ReprojectionResidual = _core.models.ReprojectionResidual
SmartReprojectionResidual = _core.models.SmartReprojectionResidual
TriangulationGate = _core.models.TriangulationGate
TriangulationResult = _core.models.TriangulationResult
inverse_depth_from_point = _core.models.inverse_depth_from_point
point_from_inverse_depth = _core.models.point_from_inverse_depth
transfer_inverse_depth = _core.models.transfer_inverse_depth

GRAVITY = np.array([0.0, 0.0, -9.81])


def preintegrate(dt, gyro, accel, bias_gyro, bias_accel, gyro_noise_density, accel_noise_density,
                 gyro_random_walk=0.0, accel_random_walk=0.0, gravity=GRAVITY, scheme="midpoint"):
    """Forster on-manifold preintegration of N raw samples.

    ``dt`` is a scalar (every sample held that long) or one step per sample; ``gyro`` and ``accel`` are N x 3.
    Returns an ``ImuPreintegration`` with ``delta_R`` (3x3), ``delta_v``, ``delta_p``, ``delta_t``, ``covariance``
    (9x9, order dtheta, dv, dp, in the frame of the first sample) and the bias Jacobians ``d_R_d_bg``,
    ``d_v_d_bg``, ``d_v_d_ba``, ``d_p_d_bg``, ``d_p_d_ba``. ``scheme``: ``"midpoint"`` applies each sample's force
    at the step's mid attitude, ``"euler"`` at its start (Forster's and GTSAM's step; models/imu_preintegration.hpp).
    """
    gyro = np.atleast_2d(np.asarray(gyro, dtype=float))
    accel = np.atleast_2d(np.asarray(accel, dtype=float))
    if gyro.ndim != 2 or gyro.shape[1] != 3 or accel.shape != gyro.shape:
        raise ValueError(f"gyro and accel must both be N x 3, got {gyro.shape} and {accel.shape}")
    dt = np.asarray(dt, dtype=float)
    if dt.ndim == 0:
        dt = np.full(len(gyro), float(dt))
    if dt.shape != (len(gyro),):
        raise ValueError(f"dt must be a scalar or hold one step per sample ({len(gyro)}), got shape {dt.shape}")
    noise = ImuNoise(gyroscope_noise_density=gyro_noise_density, accelerometer_noise_density=accel_noise_density,
                     gyroscope_random_walk=gyro_random_walk, accelerometer_random_walk=accel_random_walk)
    pim = ImuPreintegration(noise, np.asarray(bias_gyro, float), np.asarray(bias_accel, float),
                            np.asarray(gravity, float), max(len(gyro), 1), scheme)
    pim.integrate_samples(dt, gyro, accel)
    return pim


def make_gate(min_parallax_deg=1.0, min_depth=0.1, max_depth=100.0, max_reprojection_px=2.0, max_iterations=10):
    """A ``TriangulationGate`` with the given thresholds."""
    gate = TriangulationGate()
    gate.min_parallax_deg, gate.min_depth, gate.max_depth = min_parallax_deg, min_depth, max_depth
    gate.max_reprojection_px, gate.max_iterations = max_reprojection_px, max_iterations
    return gate


def triangulate(cameras, T_WC, uv, **gate):
    """Multi-view triangulation (DLT, Gauss-Newton, gating); ``cameras`` is one Camera or one per view,
    ``T_WC`` the camera-to-world 4x4 poses, ``uv`` N x 2 pixels. Returns a ``TriangulationResult`` whose
    ``status`` is 'ok' or why the track was rejected; gate thresholds as keyword arguments (see ``make_gate``)."""
    T_WC = [np.asarray(T, dtype=float) for T in T_WC]
    if isinstance(cameras, _core.models.Camera):
        cameras = [cameras] * len(T_WC)
    return _core.models.triangulate(list(cameras), T_WC, np.asarray(uv, dtype=float), make_gate(**gate))


def triangulate_stereo_matches(rig, uv_left, uv_right, **gate):
    """Every stereo match of a frame in one C++ call (row i of ``uv_left`` with row i of ``uv_right``, N x 2
    pixels each); returns (N x 3 points in the left camera frame, N statuses 'ok' or why the match was
    rejected); gate thresholds as keyword arguments (see ``make_gate``)."""
    return _core.models.triangulate_stereo_matches(rig, np.ascontiguousarray(uv_left, float).reshape(-1, 2),
                                                   np.ascontiguousarray(uv_right, float).reshape(-1, 2),
                                                   make_gate(**gate))  # fmt: skip


def triangulate_stereo(rig, uv_left, uv_right, **gate):
    """Stereo triangulation of one match; the point is in the left camera frame."""
    return _core.models.triangulate_stereo(rig, np.asarray(uv_left, float), np.asarray(uv_right, float),
                                           make_gate(**gate))
