"""P2's simulation (Simulation Setup, Table 1, Fig. 1): a torus trajectory among landmarks on four walls.

- Trajectory: the body circles a torus (major radius ``R0``, tube radius ``r``, ``windings`` turns around the
  tube per revolution), time-scaled so the average speed is 2.30 m/s, for 5 minutes. Orientation: yaw follows
  the revolution so the body x axis (the camera's optical axis) looks outwards at the walls, with sinusoidal yaw,
  pitch and roll on top (general rotation).
- Scene: points uniformly on four walls of a square room around the torus.
- Camera: monocular pinhole 752x480 at 10 Hz, 1 px Gaussian pixel noise.
- IMU: 100 Hz, P2 Table 1 noise (white sigma^2 f, bias random walk sigma^2 / f).
- Front end: :class:`slamlens.sim.tracks.TrackSimulator`, tuned to P2's 5.8 observations per track and about
  40 landmarks per image.
- Initial-state prior (P2): true pose, velocity + N(0, 0.05^2 I). Biases start at values drawn from the prior's
  bias sigma (zero mean), so the prior is consistent with the truth.

Everything analytic: positions, velocities and accelerations are exact derivatives of the torus, and the body
angular velocity is the exact rate of the Z-Y-X Euler angles, so the noise-free IMU integrates back to the
ground truth (tested).
"""

from dataclasses import asdict, dataclass

import numpy as np

from slamlens.io.calibration import CameraCalibration
from slamlens.io.states import NavStates, seconds_to_ns
from slamlens.io.stream_calibration import StreamCalibration
from slamlens.models import ImuNoise
from slamlens.sim.imu_noise import noisy_imu
from slamlens.sim.kinematics import Kinematics, ideal_imu
from slamlens.sim.observe import imu_samples, write_simulated_stream, yaml_safe
from slamlens.sim.prior import simulation_prior
from slamlens.sim.render import CameraView
from slamlens.sim.scene import points_on_box
from slamlens.sim.tracks import TrackSimulator

# P2 Table 1 (continuous densities; discrete covariances sigma^2 f and sigma^2 / f at f = 100 Hz).
P2_IMU_NOISE = ImuNoise(gyroscope_noise_density=1.2e-3, gyroscope_random_walk=2e-5,
                        accelerometer_noise_density=8e-3, accelerometer_random_walk=5.5e-5, rate_hz=100.0)  # fmt: skip


def _rot_x(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _rot_y(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rot_z(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


@dataclass
class TorusConfig:
    """All settings of the torus simulation (defaults: P2)."""

    duration: float = 300.0
    speed: float = 2.30  # average speed, m/s
    major_radius: float = 5.0
    tube_radius: float = 1.0
    windings: int = 6
    yaw_wobble: tuple = (0.25, 3)  # amplitude rad, cycles per revolution
    pitch_wobble: tuple = (0.15, 5)
    roll_wobble: tuple = (0.25, 4)
    room_half_width: float = 10.0
    wall_height: tuple = (-4.0, 4.0)
    landmark_density: float = 2.0  # points per square metre of wall
    imu_rate: float = 100.0
    camera_rate: float = 10.0
    pixel_sigma: float = 1.0
    imu_noise: bool = True
    target_per_frame: int = 40
    p_loss: float = 0.20
    reference_every: int = 5
    p_reassociate: float = 0.33
    velocity_prior_sigma: float = 0.05  # P2: N(0, 0.05^2 I)
    bias_prior_sigma: tuple = (2e-3, 2e-2)  # gyro rad/s, accel m/s^2 (not given by P2; our choice)
    pose_prior_sigma: float = 1e-4  # "true pose": a tight prior that fixes the gauge
    t0_ns: int = 0
    intrinsics: tuple = (458.654, 457.296, 376.0, 240.0)
    p_BC: tuple = (0.05, 0.0, 0.02)
    # P2's scene is monocular; a positive baseline adds a right camera (same orientation, shifted along the left
    # camera's x axis, as a rectified stereo rig), e.g. for the window-of-one filters, which need stereo.
    stereo_baseline: float = 0.0


class TorusTrajectory:
    """Analytic torus motion; :meth:`kinematics` gives exact pose, velocity, acceleration, angular velocity."""

    def __init__(self, config):
        self.c = config
        theta = np.linspace(0, 2 * np.pi, 4001)[:-1]
        mean_path_speed = np.linalg.norm(self._position_derivatives(theta)[1], axis=1).mean()  # |dp/dtheta|
        self.theta_rate = config.speed / mean_path_speed  # rad/s of revolution, so the mean speed is exact

    def _position_derivatives(self, theta):
        """p, dp/dtheta, d2p/dtheta2 on the torus."""
        R0, r, n = self.c.major_radius, self.c.tube_radius, self.c.windings
        rho, rho1, rho2 = R0 + r * np.cos(n * theta), -r * n * np.sin(n * theta), -r * n * n * np.cos(n * theta)
        c, s = np.cos(theta), np.sin(theta)
        p = np.column_stack([rho * c, rho * s, r * np.sin(n * theta)])
        d1 = np.column_stack([rho1 * c - rho * s, rho1 * s + rho * c, r * n * np.cos(n * theta)])
        d2 = np.column_stack([rho2 * c - 2 * rho1 * s - rho * c, rho2 * s + 2 * rho1 * c - rho * s,
                              -r * n * n * np.sin(n * theta)])  # fmt: skip
        return p, d1, d2

    def _angles(self, theta):
        """(angle, d angle / d theta) for yaw, pitch, roll: sinusoidal wobbles; yaw also turns with theta."""

        def wobble(amp_cycles):
            amp, cycles = amp_cycles
            return amp * np.sin(cycles * theta), amp * cycles * np.cos(cycles * theta)

        yaw, dyaw = wobble(self.c.yaw_wobble)
        return (theta + yaw, 1.0 + dyaw), wobble(self.c.pitch_wobble), wobble(self.c.roll_wobble)

    def kinematics(self, t):
        t = np.asarray(t, dtype=float)
        theta = self.theta_rate * t
        p, d1, d2 = self._position_derivatives(theta)
        (yaw, dyaw), (pitch, dpitch), (roll, droll) = self._angles(theta)
        n = t.size
        R = np.empty((n, 3, 3))
        omega = np.empty((n, 3))
        for k in range(n):
            Rx, Ry, Rz = _rot_x(roll[k]), _rot_y(pitch[k]), _rot_z(yaw[k])
            R[k] = Rz @ Ry @ Rx
            # R^T dR/dt for R = Rz Ry Rx: droll e_x + Rx^T dpitch e_y + Rx^T Ry^T dyaw e_z (times dtheta/dt).
            omega[k] = self.theta_rate * (np.array([droll[k], 0, 0]) + Rx.T @ np.array([0, dpitch[k], 0])
                                          + Rx.T @ Ry.T @ np.array([0, 0, dyaw[k]]))  # fmt: skip
        return Kinematics(t=t, R=R, p=p, v=d1 * self.theta_rate, a=d2 * self.theta_rate**2, omega=omega)


def torus_calibration(config):
    """752x480 pinhole (no distortion) looking along body x, and a right camera when ``stereo_baseline`` > 0;
    P2's IMU noise (zero when noise is off)."""
    R_BC = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])  # camera z = body x, x = -body y
    cameras = []
    for offset in [0.0] + ([config.stereo_baseline] if config.stereo_baseline > 0 else []):
        T_BC = np.eye(4)
        T_BC[:3, :3], T_BC[:3, 3] = R_BC, np.asarray(config.p_BC) + R_BC[:, 0] * offset
        cameras.append(CameraCalibration(np.array(config.intrinsics), "none", np.zeros(4), 752, 480, T_BC,
                                         config.camera_rate))  # fmt: skip
    noise = P2_IMU_NOISE.as_dict() if config.imu_noise else dict.fromkeys(P2_IMU_NOISE.FIELDS, 0.0)
    noise["rate_hz"] = config.imu_rate
    return StreamCalibration(cameras=cameras, imu=ImuNoise(**noise), pixel_sigma=config.pixel_sigma)


def simulate_torus(out, seed=0, duration=None, config=None, progress=True):
    """Simulate P2's torus scene into the stream directory ``out``; returns the result counts.

    ``config``: a TorusConfig (defaults: P2); ``duration`` (s) overrides ``config.duration``.
    """
    c = config or TorusConfig()
    if duration is not None:
        c = TorusConfig(**{**asdict(c), "duration": float(duration)})
    rng = np.random.default_rng(seed)
    calibration = torus_calibration(c)
    n_imu = int(round(c.duration * c.imu_rate)) + 1
    t = np.arange(n_imu) / c.imu_rate
    kin = TorusTrajectory(c).kinematics(t)
    omega, accel = ideal_imu(kin, calibration.gravity)
    sg, sa = c.bias_prior_sigma
    b_g0, b_a0 = rng.normal(scale=sg, size=3), rng.normal(scale=sa, size=3)
    omega_m, accel_m, b_g, b_a = noisy_imu(omega, accel, P2_IMU_NOISE, c.imu_rate, rng, b_g0, b_a0, c.imu_noise)
    t_ns = seconds_to_ns(t, c.t0_ns)
    q = kin.quaternions()
    truth = NavStates(t_ns=t_ns, p=kin.p, q_wxyz=q, v=kin.v, b_g=b_g, b_a=b_a)
    step = int(round(c.imu_rate / c.camera_rate))
    frame_samples = np.arange(0, n_imu, step)
    L = c.room_half_width
    points = points_on_box([-L, -L, c.wall_height[0]], [L, L, c.wall_height[1]], ("x-", "x+", "y-", "y+"),
                           c.landmark_density, rng)  # fmt: skip
    views = [CameraView(camera) for camera in calibration.cameras]
    tracker = TrackSimulator(rng, c.target_per_frame, c.p_loss, c.reference_every, c.p_reassociate)
    prior = simulation_prior(truth, rng, c.velocity_prior_sigma, c.bias_prior_sigma, biases_drawn_from_prior=True,
                             pose_sigma=c.pose_prior_sigma)  # fmt: skip
    meta = {"simulator": "torus", "seed": int(seed), "config": yaml_safe(asdict(c)),
            "theta_rate": float(TorusTrajectory(c).theta_rate)}  # fmt: skip
    return write_simulated_stream(out, calibration, imu_samples(t_ns, omega_m, accel_m), truth, frame_samples,
                                  views, points, tracker, rng, source="slamlens simulate torus (P2 scene)",
                                  meta=meta, prior=prior, progress=progress)  # fmt: skip
