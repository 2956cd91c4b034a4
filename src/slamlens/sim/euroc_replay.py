"""Replay a real EuRoC trajectory as a simulation with EuRoC's real sensors.

1. Fit a smooth (quintic B-spline, C4) trajectory to the ground truth (:class:`slamlens.sim.spline.SplineTrajectory`).
2. IMU: ``synthetic`` samples the spline's exact kinematics at 200 Hz and adds EuRoC's ADIS16448 noise and bias
   random walk (initial biases from the ground truth when it has them); ``real`` uses the recorded IMU stream
   and takes the true states from the ground truth (poses from the fit, velocity and biases from the states
   file when it has them, else velocity from the fit and biases unknown).
3. Scene: landmarks on the walls, floor and ceiling of a box around the trajectory: a Vicon-room-sized box
   (8 x 8 x 4 m) unless the trajectory's extent needs more (machine hall), with the density scaled so that
   nearly every frame sees more than ``target_per_frame`` landmarks.
4. Observations at 20 Hz (every 10th IMU sample) rendered through EuRoC's calibrated stereo pair (distortion,
   extrinsics), or TUM-VI's fisheye pair (``camera="tumvi"``, with its IMU's noise), with pixel noise, track loss
   (:class:`slamlens.sim.tracks.TrackSimulator`) and outliers.

:func:`simulate_builtin_replay` does the same on a compact synthetic flight in a Vicon-sized room, without data files.
"""

from dataclasses import asdict, dataclass

import numpy as np

from slamlens.io.imu import read_imu_csv
from slamlens.io.states import NavStates, read_groundtruth, seconds_to_ns
from slamlens.io.stream_calibration import STANDARD_GRAVITY, StreamCalibration
from slamlens.sim.euroc_calibration import euroc_cameras, euroc_imu_noise
from slamlens.sim.tumvi_calibration import tumvi_cameras, tumvi_imu_noise
from slamlens.sim.imu_noise import noisy_imu
from slamlens.sim.kinematics import ideal_imu
from slamlens.sim.observe import imu_samples, write_simulated_stream, yaml_safe
from slamlens.sim.prior import simulation_prior
from slamlens.sim.render import CameraView
from slamlens.sim.scene import points_on_box
from slamlens.sim.spline import SplineTrajectory
from slamlens.sim.tracks import TrackSimulator


# The rigs a replay can fly: cameras and (synthetic) IMU noise of EuRoC's VI-Sensor or TUM-VI's fisheye rig.
RIGS = {"euroc": (euroc_cameras, euroc_imu_noise), "tumvi": (tumvi_cameras, tumvi_imu_noise)}


@dataclass
class ReplayConfig:
    """Settings of a replay; defaults give 100-200 visible landmarks per frame, 1 px noise, no outliers."""

    imu: str = "synthetic"  # "synthetic" or "real"
    camera: str = "euroc"  # a key of RIGS
    mono: bool = False
    start: float = 0.0  # s after the ground truth's first pose
    duration: float = None  # s; None: to the end
    imu_rate: float = 200.0  # synthetic IMU rate
    frame_every: int = 10  # a frame every this many IMU samples (20 Hz at 200 Hz)
    pixel_sigma: float = 1.0
    imu_noise: bool = True
    target_per_frame: int = 150
    p_loss: float = 0.05
    reference_every: int = 10
    p_reassociate: float = 0.5
    outlier_rate: float = 0.0
    knot_spacing: float = 0.1
    room_min_size: tuple = (8.0, 8.0, 4.0)  # the Vicon room
    room_margin: float = 1.5  # horizontal clearance around the trajectory
    room: tuple = None  # explicit (lo, hi) box corners; None: inferred
    velocity_prior_sigma: float = 0.05
    bias_prior_sigma: tuple = (0.01, 0.05)  # gyro rad/s, accel m/s^2


def room_box(p, config):
    """Box corners (lo, hi) around positions ``p``: at least ``room_min_size``, the trajectory plus margin."""
    if config.room is not None:
        return np.asarray(config.room[0], float), np.asarray(config.room[1], float)
    lo, hi = p.min(axis=0), p.max(axis=0)
    center = 0.5 * (lo + hi)
    half = np.maximum(np.asarray(config.room_min_size[:2]) / 2, (hi - lo)[:2] / 2 + config.room_margin)
    floor = lo[2] - 0.5
    ceiling = max(hi[2] + 1.5, floor + config.room_min_size[2])
    return np.array([center[0] - half[0], center[1] - half[1], floor]), np.array([center[0] + half[0],
                                                                                  center[1] + half[1], ceiling])


def place_landmarks(lo, hi, view, R, p, target, rng):
    """Points on the six faces, the density scaled (once; visible counts are proportional to it) so that 90% of
    the probed frames see at least 1.2 x ``target`` points: close walls and corners see few points per density."""
    faces = ("x-", "x+", "y-", "y+", "z-", "z+")
    probe = np.linspace(0, len(p) - 1, min(60, len(p))).astype(int)
    density = 4.0
    points = points_on_box(lo, hi, faces, density, rng)
    visible = np.percentile([view.project(R[k], p[k], points)[1].sum() for k in probe], 10)
    density = float(np.clip(density * 1.2 * target / max(visible, 1.0), 0.5, 400.0))
    return points_on_box(lo, hi, faces, density, rng), density


def _interpolate(t_query, t, values):
    return np.column_stack([np.interp(t_query, t, values[:, j]) for j in range(values.shape[1])])


@dataclass
class ReplaySignals:
    """What a replay senses: the fitted trajectory, the IMU samples (measured) and the true states at their
    times, the IMU noise model, and whether the initial biases were drawn (the ground truth has none)."""

    spline: SplineTrajectory
    t_ns: np.ndarray
    omega: np.ndarray
    accel: np.ndarray
    truth: NavStates
    kinematics: object
    noise: object
    biases_drawn: bool


def replay_signals(groundtruth, c, rng, real_imu=None):
    """Fit the spline to ``groundtruth`` and make the IMU samples and true states of the window in ``c``."""
    t_gt = (groundtruth.t_ns - groundtruth.t_ns[0]) * 1e-9
    spline = SplineTrajectory(t_gt, groundtruth.p, groundtruth.q_wxyz, c.knot_spacing)
    t_start = c.start
    t_end = spline.t_max if c.duration is None else min(spline.t_max, c.start + c.duration)
    if t_end - t_start < 0.5:
        raise ValueError(f"replay window [{t_start}, {t_end}] s is shorter than 0.5 s (ground truth lasts "
                         f"{spline.t_max:.1f} s)")  # fmt: skip
    if c.camera not in RIGS:
        raise ValueError(f"camera must be one of {', '.join(RIGS)}, got {c.camera!r}")
    rig_cameras, rig_noise = RIGS[c.camera]
    # A recorded IMU is EuRoC's ADIS16448, whatever cameras fly with it.
    noise = rig_noise() if c.imu == "synthetic" else euroc_imu_noise()
    if c.imu == "real":
        if real_imu is None:
            raise ValueError("--imu real needs the recorded IMU stream (--imu-file)")
        t_imu_all = (real_imu.t_ns - groundtruth.t_ns[0]) * 1e-9
        keep = (t_imu_all >= t_start) & (t_imu_all <= t_end)
        if keep.sum() < 2 * c.frame_every:
            raise ValueError("the IMU stream does not overlap the replay window of the ground truth")
        t_ns, t = real_imu.t_ns[keep], t_imu_all[keep]
        kin = spline.kinematics(t)
        omega_m, accel_m = real_imu.omega[keep], real_imu.accel[keep]
        v = _interpolate(t, t_gt, groundtruth.v) if groundtruth.v is not None else kin.v
        has_bias = groundtruth.b_g is not None
        b_g = _interpolate(t, t_gt, groundtruth.b_g) if has_bias else None
        b_a = _interpolate(t, t_gt, groundtruth.b_a) if has_bias else None
        biases_drawn = False
    elif c.imu == "synthetic":
        step_ns = int(round(1e9 / c.imu_rate))
        first_ns = int(groundtruth.t_ns[0]) + int(np.ceil(t_start * 1e9 / step_ns)) * step_ns
        t_ns = np.arange(first_ns, int(groundtruth.t_ns[0]) + int(t_end * 1e9) + 1, step_ns, dtype=np.int64)
        t = (t_ns - groundtruth.t_ns[0]) * 1e-9
        kin = spline.kinematics(t)
        omega, accel = ideal_imu(kin, [0.0, 0.0, -STANDARD_GRAVITY])
        biases_drawn = groundtruth.b_g is None
        if not biases_drawn:
            b_g0, b_a0 = _interpolate(t[:1], t_gt, groundtruth.b_g)[0], _interpolate(t[:1], t_gt, groundtruth.b_a)[0]
        else:
            b_g0, b_a0 = rng.normal(scale=c.bias_prior_sigma[0], size=3), rng.normal(scale=c.bias_prior_sigma[1], size=3)
        omega_m, accel_m, b_g, b_a = noisy_imu(omega, accel, noise, c.imu_rate, rng, b_g0, b_a0, c.imu_noise)
        v = kin.v
        noise.rate_hz = c.imu_rate
    else:
        raise ValueError(f"imu must be 'synthetic' or 'real', got {c.imu!r}")
    if c.imu == "synthetic" and not c.imu_noise:
        noise = type(noise)(0.0, 0.0, 0.0, 0.0, noise.rate_hz)
    truth = NavStates(t_ns=t_ns, p=kin.p, q_wxyz=spline.quaternions(t), v=v, b_g=b_g, b_a=b_a)
    return ReplaySignals(spline, t_ns, omega_m, accel_m, truth, kin, noise, biases_drawn)


def simulate_replay(out, groundtruth, seed=0, config=None, real_imu=None, source="", progress=True, meta=None):
    """Replay ground truth ``groundtruth`` (NavStates, T_WB at int64 ns) into the stream directory ``out``.

    ``real_imu`` (ImuSamples) is required for ``config.imu == "real"``. Returns the result counts.
    """
    c = config or ReplayConfig()
    rng = np.random.default_rng(seed)
    signals = replay_signals(groundtruth, c, rng, real_imu)
    spline, t_ns, kin, truth, noise = signals.spline, signals.t_ns, signals.kinematics, signals.truth, signals.noise
    b_g, biases_drawn = truth.b_g, signals.biases_drawn
    cameras = RIGS[c.camera][0]()[: 1 if c.mono else 2]
    calibration = StreamCalibration(cameras=cameras, imu=noise, pixel_sigma=c.pixel_sigma)
    views = [CameraView(cam) for cam in cameras]
    lo, hi = room_box(groundtruth.p, c)  # the whole flight's room, whatever the replayed window
    frame_samples = np.arange(0, len(t_ns), c.frame_every)
    points, density = place_landmarks(lo, hi, views[0], kin.R[frame_samples], kin.p[frame_samples],
                                      c.target_per_frame, rng)  # fmt: skip
    tracker = TrackSimulator(rng, c.target_per_frame, c.p_loss, c.reference_every, c.p_reassociate)
    prior = simulation_prior(truth, rng, c.velocity_prior_sigma, c.bias_prior_sigma,
                             biases_drawn_from_prior=biases_drawn)  # fmt: skip
    info = {"simulator": "euroc-replay", "seed": int(seed), "config": yaml_safe(asdict(c)),
            "spline_position_rms_m": spline.position_rms, "spline_rotation_rms_rad": spline.rotation_rms,
            "room": [lo.tolist(), hi.tolist()], "landmark_density_per_m2": density,
            "landmark_points": int(points.shape[0]), "biases_known": b_g is not None, **(meta or {})}  # fmt: skip
    return write_simulated_stream(out, calibration, imu_samples(t_ns, signals.omega, signals.accel), truth, frame_samples,
                                  views, points, tracker, rng, outlier_rate=c.outlier_rate, source=source,
                                  meta=info, prior=prior, progress=progress)  # fmt: skip


def simulate_euroc_replay(out, groundtruth_file, seed=0, config=None, imu_file=None, progress=True):
    """Replay a ground-truth file (TUM or ASL states CSV); ``imu_file`` is an EuRoC ``imu0/data.csv``."""
    c = config or ReplayConfig()
    real_imu = read_imu_csv(imu_file, euroc=True) if imu_file is not None else None
    return simulate_replay(out, read_groundtruth(groundtruth_file), seed=seed, config=c, real_imu=real_imu,
                           source=f"slamlens simulate euroc-replay ({groundtruth_file})", progress=progress,
                           meta={"groundtruth_file": str(groundtruth_file),
                                 "imu_file": None if imu_file is None else str(imu_file)})  # fmt: skip


def builtin_trajectory(duration=30.0, rate=200.0, t0_ns=1_000_000_000):
    """A compact synthetic flight in a Vicon-sized room (no data files): a figure-eight at about 1 m/s with
    height changes, the forward-looking camera (body z, as on EuRoC's MAV) sweeping +-60 deg in yaw."""
    from slamlens import lie

    t = np.arange(int(round(duration * rate)) + 1) / rate
    w = 2 * np.pi / 12.0  # one figure-eight every 12 s
    p = np.column_stack([1.8 * np.sin(w * t), 1.2 * np.sin(2 * w * t), 1.3 + 0.3 * np.sin(1.5 * w * t)])
    # Body x up, y to the left-hand side, z forward: the camera (z_C ~ z_B, y_C ~ -x_B) looks ahead, image y down.
    R_base = np.array([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]])
    yaw = np.radians(60) * np.sin(0.5 * w * t)
    q = []
    for k in range(t.size):
        tilt = lie.so3_exp([0.08 * np.sin(2.3 * w * t[k]), 0.06 * np.sin(1.7 * w * t[k]), 0.0])
        q.append(lie.rot_to_quat(lie.so3_exp([0, 0, yaw[k]]) @ tilt @ R_base))
    return NavStates(t_ns=seconds_to_ns(t, t0_ns), p=p, q_wxyz=np.array(q))


def simulate_builtin_replay(out, seed=0, duration=30.0, config=None, progress=True):
    """The replay simulator on :func:`builtin_trajectory` with EuRoC's calibration: works without data files."""
    return simulate_replay(out, builtin_trajectory(duration), seed=seed, config=config or ReplayConfig(),
                           source=f"slamlens built-in replay (synthetic figure-eight, {(config or ReplayConfig()).camera} sensors)",
                           progress=progress)  # fmt: skip
