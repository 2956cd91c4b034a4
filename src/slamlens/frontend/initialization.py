"""Initial state of a stream: its prior (simulations, P2), else -- a recording of real or rendered images through
the front end -- static initialization when it starts at rest, or initialization in motion from its first second
(docs/initialization.md). One start for every back end: the presets and the GTSAM peers. Never the ground truth.

Static initialization (what a VIO system does on the ground): over the first ``window_s`` seconds the mean
specific force points opposite to gravity, which fixes roll and pitch (yaw is unobservable and set to 0), and
the mean angular rate is the gyro bias. The accelerometer bias is not separable from tilt here; it starts at 0
with a prior sigma that covers it.
"""

from dataclasses import dataclass

import numpy as np

from slamlens import lie
from slamlens.frontend.stereo_odometry import stereo_odometry
from slamlens.frontend.visual_inertial_alignment import align

# Prior sigmas for a static start, order (dtheta, dv, dp, db_g, db_a): tilt from gravity alignment is good to a
# fraction of a degree; yaw and position are fixed by convention (gauge), so tiny; velocity ~0 when static.
STATIC_PRIOR_SIGMA = np.array([0.01, 0.01, 1e-4] + [0.02] * 3 + [1e-4] * 3 + [0.005] * 3 + [0.05] * 3)
WINDOW_S = 1.0  # both starts use the first second
# At rest the stereo odometry of the first second stays within this of its start (measured on the real V1_01
# frames, rotors running: 2 mm with KLT, 3 mm with BRISK); the IMU alone cannot tell rest from flight at constant
# velocity.
REST_MAX_DISPLACEMENT_M = 0.02
# A start in motion: the fit's standard deviations times this, but at least the floors below (the fit reuses the
# first second's frames that the estimator then processes, and leaves out the accelerometer bias).
MOTION_SIGMA_FACTOR = 3.0
MOTION_MIN_TILT_SIGMA = 0.01  # rad, as the static start
MOTION_MIN_VELOCITY_SIGMA = 0.05  # m/s, P2's initial velocity noise


@dataclass
class EngineStart:
    """Mean and covariance of (NavState, Bias) at the first frame; ``source`` says where they came from."""

    R: np.ndarray
    v: np.ndarray
    p: np.ndarray
    bias: np.ndarray  # (b_g, b_a)
    covariance: np.ndarray  # 15 x 15
    source: str


def start_from_prior(prior):
    """The stream's ``initial_state.yaml`` (P2: true pose, velocity with N(0, 0.05^2 I) noise)."""
    return EngineStart(R=lie.quat_to_rot(prior.q_wxyz), v=np.asarray(prior.v, float), p=np.asarray(prior.p, float),
                       bias=np.concatenate([prior.b_g, prior.b_a]), covariance=prior.covariance,
                       source="stream initial_state.yaml")  # fmt: skip


def gravity_aligned_rotation(mean_accel):
    """R_WB with yaw 0 such that R_WB @ mean_accel points along +z (the specific force at rest is -g)."""
    f = np.asarray(mean_accel, dtype=float)
    norm = np.linalg.norm(f)
    if norm < 1e-6:
        raise ValueError("static initialization: zero mean accelerometer reading")
    z_B = f / norm  # the world's up axis expressed in the body frame
    axis = np.cross(z_B, [0.0, 0.0, 1.0])
    s, c = np.linalg.norm(axis), float(np.dot(z_B, [0.0, 0.0, 1.0]))
    if s < 1e-12:
        return np.eye(3) if c > 0 else lie.so3_exp([np.pi, 0.0, 0.0])
    R = lie.so3_exp(axis / s * np.arctan2(s, c))
    # Remove the yaw this rotation may carry (yaw is not observable; fix it to zero).
    yaw = np.arctan2(R[1, 0], R[0, 0])
    return lie.so3_exp([0.0, 0.0, -yaw]) @ R


def start_static(imu_t, gyro, accel, t_first_frame, window_s=1.0, max_gyro_std=0.25, gravity=9.81):
    """Static initialization from the IMU samples in [t_first_frame - window_s, t_first_frame].

    Raises ValueError if there are too few samples or the platform is visibly moving (gyro spread or specific
    force far from g), naming what was measured. The gyro gate is loose on purpose: spinning rotors shake the
    IMU (V1_01_easy on the ground: 0.08 rad/s std) while the mean stays an unbiased rate estimate.
    """
    imu_t = np.asarray(imu_t, dtype=float)
    pick = (imu_t >= t_first_frame - window_s) & (imu_t <= t_first_frame + 1e-9)
    if pick.sum() < 10:
        pick = imu_t <= imu_t[0] + window_s  # the stream starts with the first frame: use the first second
    if pick.sum() < 10:
        raise ValueError(f"static initialization: only {int(pick.sum())} IMU samples in the first {window_s} s")
    g_mean, a_mean = gyro[pick].mean(axis=0), accel[pick].mean(axis=0)
    spread = gyro[pick].std(axis=0).max()
    if spread > max_gyro_std:
        raise ValueError(f"static initialization: gyro std {spread:.3f} rad/s > {max_gyro_std}: not static")
    if abs(np.linalg.norm(a_mean) - gravity) > 0.5:
        raise ValueError(f"static initialization: |mean accel| = {np.linalg.norm(a_mean):.2f} m/s^2, expected ~g")
    return EngineStart(R=gravity_aligned_rotation(a_mean), v=np.zeros(3), p=np.zeros(3),
                       bias=np.concatenate([g_mean, np.zeros(3)]), covariance=np.diag(STATIC_PRIOR_SIGMA**2),
                       source=f"static initialization over {int(pick.sum())} IMU samples")  # fmt: skip


def start_in_motion(window, alignment):
    """The start at the window's first frame from its alignment: world W = gravity up and the body's yaw 0 at the
    first frame, position 0 (the gauge of the static start)."""
    R_VB = window.T_VB[0, :3, :3]
    R_WB = gravity_aligned_rotation(-R_VB.T @ alignment.g)  # the body's up axis, as the static start's
    R_WV = R_WB @ R_VB.T
    sigma = STATIC_PRIOR_SIGMA.copy()
    sigma[0:2] = max(MOTION_SIGMA_FACTOR * alignment.sigma_tilt, MOTION_MIN_TILT_SIGMA)
    sigma[3:6] = max(MOTION_SIGMA_FACTOR * alignment.sigma_v0, MOTION_MIN_VELOCITY_SIGMA)
    return EngineStart(R=R_WB, v=R_WV @ alignment.v[0], p=np.zeros(3),
                       bias=np.concatenate([alignment.b_g, np.zeros(3)]), covariance=np.diag(sigma**2),
                       source=f"initialization in motion: stereo odometry of frames 0-{len(window.t_ns) - 1} "
                              f"({window.seconds:.2f} s) aligned with the IMU (position residual "
                              f"{1000 * alignment.position_rms_m:.1f} mm)")  # fmt: skip


def start_for_stream(stream, t_first_frame):
    """How every estimator on a stream starts: its ``initial_state.yaml`` when it has one (simulations); else
    static initialization when the first second is at rest for the IMU and for the images (stereo odometry within
    REST_MAX_DISPLACEMENT_M; a stream without stereo is judged by its IMU alone); else initialization in motion
    from the first second. Never the ground truth. ValueError when neither start works, saying why for both."""
    if stream.initial_state is not None:
        return start_from_prior(stream.initial_state)
    imu = stream.imu
    try:
        static, not_static = start_static(stream.seconds(imu.t_ns), imu.omega, imu.accel, t_first_frame), ""
    except ValueError as exc:
        static, not_static = None, str(exc)
    try:
        window, no_odometry = stereo_odometry(stream, WINDOW_S), ""
    except ValueError as exc:
        window, no_odometry = None, str(exc)
    first = f"the first {WINDOW_S:g} s (t = {t_first_frame:.2f}-{t_first_frame + WINDOW_S:.2f} s)"
    if static is not None:
        if window is None:
            static.source += f"; images not checked for rest ({no_odometry})"
            return static
        moved = window.max_displacement()
        if moved <= REST_MAX_DISPLACEMENT_M:
            static.source += f"; images at rest (stereo odometry within {1000 * moved:.0f} mm)"
            return static
        not_static = (f"the IMU looks static but the stereo odometry moves {moved:.2f} m in {window.seconds:.2f} s "
                      "(flight at constant velocity)")  # fmt: skip
    if window is None:
        raise ValueError(f"cannot initialize from {first}: not at rest ({not_static}), and no initialization in "
                         f"motion: {no_odometry}")  # fmt: skip
    try:
        return start_in_motion(window, align(window, imu, stream.calibration.imu,
                                             float(np.linalg.norm(stream.calibration.gravity))))  # fmt: skip
    except ValueError as exc:
        raise ValueError(f"cannot initialize from {first}: not at rest ({not_static}), and initialization in "
                         f"motion fails: {exc}") from None  # fmt: skip
