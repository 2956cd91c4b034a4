"""IMU side of the peers: GTSAM combined-preintegration parameters from the stream's calibration, and the
integration of one frame interval from the samples the stream hands out with each frame.

The samples are instantaneous readings; the interval [t_{k-1}, t_k] is cut at every sample time and each piece
integrates the reading linearly interpolated at its midpoint (second-order accurate, exact for readings that vary
linearly in time). Beyond the newest sample the reading is held, so nothing after t_k is used (causal).

GTSAM's discrete step applies the specific force with the attitude at the start of the step, a first-order
error of about dt^2/2 |omega x a| per step (measured on the torus: 2.6e-3 m/s over a 0.1 s frame interval).
Each piece's accelerometer reading is therefore fed rotated by half the piece's rotation,
``Exp(omega_hat dt / 2) (a - b_a_hat) + b_a_hat`` with the linearization bias, i.e. the force expressed at the
piece's mid attitude; that makes the velocity second order (measured: 1.2e-5 m/s over the same interval).
It is the engine's default step too (``imu_integration=midpoint``, cpp/slamlens/models/imu_preintegration.hpp;
tests/test_imu_preintegration.py checks that both give the same deltas).
"""

import numpy as np

from slamlens import lie
from slamlens.io.imu import interval_readings
from slamlens.peers.settings import nonzero


def combined_params(gtsam, calibration, settings):
    """PreintegrationCombinedParams from calibration.yaml's continuous-time densities (zeros replaced, see
    PeerSettings)."""
    imu = calibration.imu
    params = gtsam.PreintegrationCombinedParams(np.asarray(calibration.gravity, dtype=float))
    sigma = lambda value, if_zero: nonzero(value, if_zero) ** 2 * np.eye(3)  # noqa: E731
    params.setGyroscopeCovariance(sigma(imu.gyroscope_noise_density, settings.gyro_noise_if_zero))
    params.setAccelerometerCovariance(sigma(imu.accelerometer_noise_density, settings.accel_noise_if_zero))
    params.setBiasOmegaCovariance(sigma(imu.gyroscope_random_walk, settings.gyro_walk_if_zero))
    params.setBiasAccCovariance(sigma(imu.accelerometer_random_walk, settings.accel_walk_if_zero))
    params.setIntegrationCovariance(settings.integration_sigma**2 * np.eye(3))
    if settings.bias_init_sigma is not None:
        if not hasattr(params, "setBiasAccOmegaInit"):
            raise ValueError("peer setting 'bias_init_sigma' needs GTSAM 4.2's biasAccOmegaInit (4.3 removed it)")
        params.setBiasAccOmegaInit(settings.bias_init_sigma**2 * np.eye(6))
    return params


class ImuIntervals:
    """Feeds each frame's IMU samples into a fresh PreintegratedCombinedMeasurements for [t_{k-1}, t_k]."""

    def __init__(self, gtsam, params):
        self.gtsam = gtsam
        self.params = params
        self.last_t_ns = None  # newest sample seen so far (carried into the next interval)
        self.last_reading = None  # (6,) omega, accel

    def remember(self, samples):
        """Keep the newest reading of ``samples`` (call for frame 0, whose samples precede the first state)."""
        if len(samples):
            self.last_t_ns = int(samples.t_ns[-1])
            self.last_reading = np.concatenate([samples.omega[-1], samples.accel[-1]])

    def integrate(self, samples, t_start_ns, t_end_ns, bias):
        """Preintegrated measurement over [t_start_ns, t_end_ns] with linearization bias ``bias``.

        Returns None when there is no reading at all to integrate (no IMU data yet).
        """
        times, readings = [], []
        if self.last_t_ns is not None:
            times.append(self.last_t_ns)
            readings.append(self.last_reading)
        if len(samples):
            times.extend(int(t) for t in samples.t_ns)
            readings.extend(np.hstack([samples.omega, samples.accel]))
        self.remember(samples)
        if not times:
            return None
        steps, values = interval_readings(times, np.asarray(readings), t_start_ns, t_end_ns)
        pim = self.gtsam.PreintegratedCombinedMeasurements(self.params, bias)
        b_g, b_a = bias.gyroscope(), bias.accelerometer()
        for (omega, accel), dt in zip(zip(values[:, :3], values[:, 3:]), steps):
            if dt > 0:
                accel_mid = lie.so3_exp((omega - b_g) * (0.5 * dt)) @ (accel - b_a) + b_a
                pim.integrateMeasurement(accel_mid, omega, dt)
        return pim
