"""Initialization in motion: the visual-inertial alignment of a stereo odometry window with the IMU
(docs/initialization.md has the equations and their sources).

The metric body poses ``(R_k, p_k)`` of the first second (:func:`slamlens.frontend.stereo_odometry.stereo_odometry`,
in the first left camera frame V) and the IMU preintegrated between consecutive frames (Forster et al., IEEE
T-RO 2017: ``dR_k, dv_k, dp_k`` and their bias Jacobians) give, by linear least squares:

1. the gyro bias, from ``R_k^T R_{k+1} = dR_k Exp(J^R_k db_g)`` (Qin et al., VINS-Mono, IEEE T-RO 2018, eq. 15):
   rows ``J^R_k db_g = Log(dR_k^T R_k^T R_{k+1})``, solved twice with re-preintegration;
2. every frame's velocity ``v_k`` and gravity ``g`` in V, from (VINS-Mono eq. 17 without its scale, which
   stereo fixes)
   ``p_{k+1} - p_k = v_k dt + g dt^2 / 2 + R_k dp_k`` and ``v_{k+1} - v_k = g dt + R_k dv_k``;
3. gravity refined on the sphere ``|g| = G`` (VINS-Mono Sec. V-B-3): ``g = G n + B w`` with ``B`` a basis of the
   tangent plane at the current direction ``n``, solved for ``(v, w)`` and renormalized, four times.

The accelerometer bias is not separable from the tilt over one second of gentle flight (it needs rotation
about two axes); it starts at 0 with the static start's prior sigma, as in ORB-SLAM3's and OpenVINS' starts.
"""

from dataclasses import dataclass

import numpy as np

from slamlens import lie
from slamlens.io.imu import interval_readings
from slamlens.models import preintegrate

POSITION_SIGMA_M = 0.005  # stereo odometry position noise between consecutive frames
VELOCITY_SIGMA_MPS = 0.005  # one interval's IMU velocity change (an accelerometer bias of 0.1 m/s^2 over 50 ms)
GRAVITY_TOLERANCE = 0.1  # the unconstrained gravity's norm may differ from G by this fraction
MAX_POSITION_RMS_M = 0.02  # beyond this the poses and the IMU disagree: wrong poses or wrong calibration
GRAVITY_REFINEMENTS = 4


@dataclass
class Alignment:
    """The fit in V: gyro bias, every frame's velocity ``v`` (K, 3), gravity ``g``; the standard deviations of the
    first velocity (per axis, m/s) and of the gravity direction (rad); the position residual (m rms per axis)."""

    b_g: np.ndarray
    v: np.ndarray
    g: np.ndarray
    sigma_v0: float
    sigma_tilt: float
    position_rms_m: float


def _intervals(window, imu, b_g, noise):
    """Preintegrated measurements between consecutive frames of the window, bias ``b_g`` (accel bias 0)."""
    readings = np.hstack([imu.omega, imu.accel])
    densities = [max(d, 1e-9) for d in (noise.gyroscope_noise_density, noise.accelerometer_noise_density)]
    out = []
    for k, (a, b) in enumerate(zip(window.t_ns[:-1], window.t_ns[1:])):
        lo = max(int(np.searchsorted(imu.t_ns, a)) - 1, 0)
        hi = int(np.searchsorted(imu.t_ns, b, side="right")) + 1
        if hi - lo < 2:
            raise ValueError(f"no IMU samples around frames {k} and {k + 1}")
        steps, values = interval_readings(imu.t_ns[lo:hi], readings[lo:hi], a, b)
        out.append(preintegrate(steps, values[:, :3], values[:, 3:], b_g, np.zeros(3), *densities))
    return out


def gyro_bias(window, imu, noise, iterations=2):
    """Gyro bias (3,) from the odometry's relative rotations (step 1)."""
    R = window.T_VB[:, :3, :3]
    b_g = np.zeros(3)
    for _ in range(iterations):
        pims = _intervals(window, imu, b_g, noise)
        A = np.vstack([np.asarray(pim.d_R_d_bg) for pim in pims])
        r = np.concatenate([lie.so3_log(np.asarray(pim.delta_R).T @ R[k].T @ R[k + 1])
                            for k, pim in enumerate(pims)])  # fmt: skip
        b_g = b_g + np.linalg.lstsq(A, r, rcond=None)[0]
    return b_g


def _rows(window, pims, gravity_columns):
    """Weighted linear system in (v_0..v_{K-1}, gravity parameters) of step 2; ``gravity_columns(dt)`` maps the
    gravity parameters to (position rows, velocity rows) coefficients and their constant part."""
    R, p = window.T_VB[:, :3, :3], window.T_VB[:, :3, 3]
    K = len(window.t_ns)
    blocks, rhs = [], []
    for k, pim in enumerate(pims):
        dt = float(pim.delta_t)
        G_p, G_v, c_p, c_v = gravity_columns(dt)
        pos = np.zeros((3, 3 * K + G_p.shape[1]))
        pos[:, 3 * k:3 * k + 3] = dt * np.eye(3)
        pos[:, 3 * K:] = G_p
        vel = np.zeros_like(pos)
        vel[:, 3 * k:3 * k + 3] = -np.eye(3)
        vel[:, 3 * k + 3:3 * k + 6] = np.eye(3)
        vel[:, 3 * K:] = G_v
        blocks += [pos / POSITION_SIGMA_M, vel / VELOCITY_SIGMA_MPS]
        rhs += [(p[k + 1] - p[k] - R[k] @ np.asarray(pim.delta_p) - c_p) / POSITION_SIGMA_M,
                (R[k] @ np.asarray(pim.delta_v) - c_v) / VELOCITY_SIGMA_MPS]  # fmt: skip
    return np.vstack(blocks), np.concatenate(rhs)


def _tangent_basis(n):
    b1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    b1 /= np.linalg.norm(b1)
    return np.column_stack([b1, np.cross(n, b1)])


def align(window, imu, noise, gravity_norm):
    """The :class:`Alignment` of the odometry window with the IMU; ValueError when the fit is unusable (gravity
    far from ``gravity_norm``, poses and IMU disagreeing)."""
    b_g = gyro_bias(window, imu, noise)
    pims = _intervals(window, imu, b_g, noise)
    K = len(window.t_ns)
    A, y = _rows(window, pims, lambda dt: (0.5 * dt**2 * np.eye(3), -dt * np.eye(3), 0.0, 0.0))
    g = np.linalg.lstsq(A, y, rcond=None)[0][3 * K:]
    if abs(np.linalg.norm(g) / gravity_norm - 1) > GRAVITY_TOLERANCE:
        raise ValueError(f"the gravity the poses and the IMU agree on has |g| = {np.linalg.norm(g):.2f} m/s^2, "
                         f"expected {gravity_norm:.2f}")  # fmt: skip
    for _ in range(GRAVITY_REFINEMENTS):
        n = g / np.linalg.norm(g)
        B = _tangent_basis(n)
        A, y = _rows(window, pims, lambda dt: (0.5 * dt**2 * B, -dt * B, 0.5 * dt**2 * gravity_norm * n,
                                               -dt * gravity_norm * n))  # fmt: skip
        x = np.linalg.lstsq(A, y, rcond=None)[0]
        g = gravity_norm * n + B @ x[3 * K:]
        g *= gravity_norm / np.linalg.norm(g)
    residual = A @ x - y
    position_rms = float(np.sqrt(np.mean(residual[0::6] ** 2 + residual[1::6] ** 2 + residual[2::6] ** 2) / 3))
    position_rms *= POSITION_SIGMA_M
    if position_rms > MAX_POSITION_RMS_M:
        raise ValueError(f"the stereo poses and the IMU disagree by {1000 * position_rms:.0f} mm rms per frame "
                         f"interval (at most {1000 * MAX_POSITION_RMS_M:.0f})")  # fmt: skip
    # Standard deviations of the linear fit, scaled by its residual when that exceeds the assumed noise.
    scale = max(1.0, float(residual @ residual) / max(residual.size - x.size, 1))
    covariance = np.linalg.inv(A.T @ A) * scale
    sigma_v0 = float(np.sqrt(np.trace(covariance[:3, :3]) / 3))
    sigma_tilt = float(np.sqrt(np.trace(covariance[3 * K:, 3 * K:]) / 2)) / gravity_norm
    return Alignment(b_g, x[:3 * K].reshape(K, 3), g, sigma_v0, sigma_tilt, position_rms)
