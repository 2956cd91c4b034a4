"""Discrete IMU noise and bias random walk from continuous densities (P2 Table 1; EuRoC ``imu0/sensor.yaml``).

At rate f, each sample gets white noise of covariance ``sigma^2 f I`` and the bias takes a random-walk step of
covariance ``sigma_b^2 / f I`` between samples (P2 Table 1's discrete covariances).
"""

import numpy as np


def noisy_imu(omega, accel, noise, rate_hz, rng, b_g0, b_a0, enabled=True):
    """Add biases and noise to ideal samples.

    Returns ``(omega_m, accel_m, b_g, b_a)``: measured samples and the true biases (N, 3) at each sample:
    ``omega_m[k] = omega[k] + b_g[k] + n_g[k]`` and likewise for the accelerometer; ``b[k+1] = b[k] + w[k]``.
    With ``enabled=False`` the biases stay at ``b_g0``, ``b_a0`` and no noise is added.
    """
    n = omega.shape[0]
    b_g = np.tile(np.asarray(b_g0, dtype=float), (n, 1))
    b_a = np.tile(np.asarray(b_a0, dtype=float), (n, 1))
    if not enabled:
        return omega + b_g, accel + b_a, b_g, b_a
    f = float(rate_hz)
    # Draw in a fixed order so that a seed gives the same stream on every machine.
    walk_g = rng.normal(scale=noise.gyroscope_random_walk / np.sqrt(f), size=(n, 3))
    walk_a = rng.normal(scale=noise.accelerometer_random_walk / np.sqrt(f), size=(n, 3))
    white_g = rng.normal(scale=noise.gyroscope_noise_density * np.sqrt(f), size=(n, 3))
    white_a = rng.normal(scale=noise.accelerometer_noise_density * np.sqrt(f), size=(n, 3))
    walk_g[0] = walk_a[0] = 0.0  # the first sample carries the initial bias itself
    b_g += np.cumsum(walk_g, axis=0)
    b_a += np.cumsum(walk_a, axis=0)
    return omega + b_g + white_g, accel + b_a + white_a, b_g, b_a
