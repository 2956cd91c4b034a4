"""Sensor models (C++ ``cpp/slamlens/models`` and the residual blocks of ``cpp/slamlens/cost``).

Cameras, stereo rig, Forster IMU preintegration, IMU and reprojection residual blocks, triangulation.
Variables are passed to residual blocks as their raw storage (``cost/variable_kind.hpp``); ``nav_state_storage``
and friends build it from matrices.
"""

import numpy as np

from slamlens import _core

Camera = _core.models.Camera
ImuNoise = _core.models.ImuNoise
ImuPreintegration = _core.models.ImuPreintegration
ImuResidual = _core.models.ImuResidual

GRAVITY = np.array([0.0, 0.0, -9.81])


def nav_state_storage(R, v, p):
    """NavState storage (15): R column-major, v, p."""
    R = np.asarray(R, dtype=float).reshape(3, 3)
    return np.concatenate([R.flatten(order="F"), np.asarray(v, float).reshape(3), np.asarray(p, float).reshape(3)])


def pose_storage(R, p):
    """Pose storage (12): R column-major, p."""
    R = np.asarray(R, dtype=float).reshape(3, 3)
    return np.concatenate([R.flatten(order="F"), np.asarray(p, float).reshape(3)])


def split_nav_state(x):
    """(R, v, p) of a NavState storage vector."""
    x = np.asarray(x, dtype=float)
    return x[:9].reshape(3, 3, order="F"), x[9:12].copy(), x[12:15].copy()


def preintegrate(dt, gyro, accel, bias_gyro, bias_accel, gyro_noise_density, accel_noise_density,
                 gyro_random_walk=0.0, accel_random_walk=0.0, gravity=GRAVITY):
    """Forster on-manifold preintegration of N raw samples.

    ``dt`` is a scalar (every sample held that long) or one step per sample; ``gyro`` and ``accel`` are N x 3.
    Returns an ``ImuPreintegration`` with ``delta_R`` (3x3), ``delta_v``, ``delta_p``, ``delta_t``, ``covariance``
    (9x9, order dtheta, dv, dp, in the frame of the first sample) and the bias Jacobians ``d_R_d_bg``,
    ``d_v_d_bg``, ``d_v_d_ba``, ``d_p_d_bg``, ``d_p_d_ba``.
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
    noise = ImuNoise(float(gyro_noise_density), float(accel_noise_density), float(gyro_random_walk),
                     float(accel_random_walk))
    pim = ImuPreintegration(noise, np.asarray(bias_gyro, float), np.asarray(bias_accel, float),
                            np.asarray(gravity, float), max(len(gyro), 1))
    pim.integrate_samples(dt, gyro, accel)
    return pim
