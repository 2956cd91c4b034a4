"""A clipped IMU is flagged from its readings alone: a noisy sensor never repeats one value ten samples in a row,
a saturated one does at its range limit (slamlens.estimators.health.ImuSaturation)."""

import numpy as np

from slamlens.estimators.health import MIN_SATURATED_SAMPLES, HealthMonitor, ImuSaturation
from slamlens.io.imu import read_imu_csv


def held_axes(omega, accel, chunk=10):
    """Every (axis, value) flagged when the samples arrive ``chunk`` at a time, as frames bring them."""
    saturation, flagged = ImuSaturation(), set()
    for i in range(0, len(omega), chunk):
        flagged |= {(axis, value) for axis, value, _ in saturation.add(omega[i:i + chunk], accel[i:i + chunk])}
    return flagged


def v101_imu(data_dir):
    return read_imu_csv(data_dir / "euroc" / "V1_01_easy_head" / "mav0" / "imu0" / "data.csv", euroc=True)


def test_real_euroc_imu_is_never_taken_for_saturated(data_dir):
    # V1_01's whole flight (146 s at 200 Hz, quantized readings): its longest run of equal readings is 4 samples.
    imu = v101_imu(data_dir)
    assert len(imu.t_ns) > 20000
    assert held_axes(imu.omega, imu.accel) == set()


def test_the_same_flight_clipped_is_flagged_on_the_clipped_axes(data_dir):
    imu = v101_imu(data_dir)
    omega, accel = imu.omega.copy(), imu.accel.copy()
    during = slice(4000, 4400)  # 2 s
    omega[during] = np.clip(omega[during], -0.3, 0.3)
    accel[during] = np.clip(accel[during], -4.0, 4.0)
    flagged = held_axes(omega, accel)
    # V1_01's accelerometer x reads about +9 m/s^2 (gravity, the IMU mounted sideways): held at the limit.
    assert (3, 4.0) in flagged
    assert {value for _, value in flagged} <= {0.3, -0.3, 4.0, -4.0}


def test_a_run_shorter_than_the_threshold_is_not_flagged():
    omega = np.tile([0.3, 0.1, 0.0], (MIN_SATURATED_SAMPLES - 1, 1))
    accel = np.tile([0.0, 0.0, 9.81], (MIN_SATURATED_SAMPLES - 1, 1))
    saturation = ImuSaturation()
    assert saturation.add(omega, accel) == []
    # One more equal reading, in the next frame, reaches it (gyro z and accel x, y read zero: never flagged).
    assert {a for a, _, n in saturation.add(omega[:1], accel[:1])} == {0, 1, 5}


class _Result:
    """The FrameResult fields the monitor reads, for a healthy frame."""

    visual_chi2, visual_dof, landmarks_used, landmarks_rejected, landmarks_undetermined = 10.0, 20, 10, 0, 0
    tracks_refused = tracks_low_parallax = 0
    imu_gap_s = 0.005
    covariance = np.eye(15) * 1e-4


class _Imu:
    def __init__(self, omega, accel):
        self.omega, self.accel = omega, accel


def test_the_monitor_degrades_the_run_with_the_axis_named_and_skips_noise_free_streams():
    ramp = np.arange(10)[:, None] * 1e-3
    clipped = _Imu(np.hstack([np.full((10, 1), 0.3), 0.01 + ramp, 0.02 + ramp]),  # gyro x held at 0.3 rad/s
                   np.hstack([np.full((10, 1), 4.0), 0.2 + ramp, -3.0 + ramp]))  # accel x held at 4 m/s^2
    monitor = HealthMonitor()
    for frame in range(3):
        monitor.add(frame, 0.05 * frame, _Result(), clipped)
    assert monitor.status() == "degraded"
    [stretch] = [s for s in monitor.summary()["stretches"] if s["reason"] == "imu saturated"]
    assert stretch["frames"] == 3 and stretch["first_frame"] == 0
    assert "gyro x read 0.3 rad/s" in stretch["detail"] and "accel x read 4 m/s^2" in stretch["detail"]
    quiet = HealthMonitor(imu_noise_declared=False)
    for frame in range(3):
        quiet.add(frame, 0.05 * frame, _Result(), clipped)
    assert quiet.status() == "ok"
