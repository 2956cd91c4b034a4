"""A reference IMU integrator for tests and checks: the true state propagated through the measured samples.

State (R_WB, v, p) with ``dR/dt = R [omega - b_g]x``, ``dv/dt = R (a - b_a) + g``, ``dp/dt = v``, integrated by
classical RK4 over each sample interval. RK4 needs the measurements at mid-interval; they come from cubic
interpolation of the (uniformly spaced) samples, ``(-f[k-1] + 9 f[k] + 9 f[k+1] - f[k+2]) / 16`` (one-sided
quadratic at the ends), so the scheme is fourth order for smooth motion: with noise-free samples of a smooth
trajectory the error is far below any sensor noise, which is what the simulator tests rely on.
"""

import numpy as np

from slamlens import lie


def _quat_mul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])  # fmt: skip


def _midpoints(f):
    """Values halfway between consecutive samples by cubic (Catmull-Rom-style) interpolation."""
    n = f.shape[0]
    mid = np.empty((n - 1, f.shape[1]))
    if n == 2:
        return 0.5 * (f[0] + f[1])[None]
    mid[1:-1] = (-f[:-3] + 9 * f[1:-2] + 9 * f[2:-1] - f[3:]) / 16
    mid[0] = (3 * f[0] + 6 * f[1] - f[2]) / 8
    mid[-1] = (-f[-3] + 6 * f[-2] + 3 * f[-1]) / 8
    return mid


def integrate_imu(t, omega, accel, R0, v0, p0, gravity, b_g=None, b_a=None):
    """Propagate (R0, v0, p0) at ``t[0]`` through samples ``omega``, ``accel`` (N, 3) at times ``t`` (N,) s.

    ``b_g``, ``b_a``: biases to subtract, (3,) or per sample (N, 3). Returns ``R`` (N, 3, 3), ``v``, ``p``
    (N, 3) at every sample time.
    """
    t = np.asarray(t, dtype=float)
    g = np.asarray(gravity, dtype=float)
    w = np.asarray(omega, float) - (0.0 if b_g is None else np.broadcast_to(b_g, omega.shape))
    a = np.asarray(accel, float) - (0.0 if b_a is None else np.broadcast_to(b_a, accel.shape))
    n = t.size
    q = lie.rot_to_quat(np.asarray(R0, float))
    v, p = np.asarray(v0, float).copy(), np.asarray(p0, float).copy()
    Rs, vs, ps = np.empty((n, 3, 3)), np.empty((n, 3)), np.empty((n, 3))
    Rs[0], vs[0], ps[0] = lie.quat_to_rot(q), v, p
    if n < 2:
        return Rs, vs, ps
    w_mid, a_mid = _midpoints(w), _midpoints(a)

    def deriv(q_, v_, w_, a_):
        return 0.5 * _quat_mul(q_, np.concatenate(([0.0], w_))), lie.quat_to_rot(q_ / np.linalg.norm(q_)) @ a_ + g, v_

    for k in range(n - 1):
        h = t[k + 1] - t[k]
        stages = ((w[k], a[k]), (w_mid[k], a_mid[k]), (w_mid[k], a_mid[k]), (w[k + 1], a[k + 1]))
        k1 = deriv(q, v, *stages[0])
        k2 = deriv(q + 0.5 * h * k1[0], v + 0.5 * h * k1[1], *stages[1])
        k3 = deriv(q + 0.5 * h * k2[0], v + 0.5 * h * k2[1], *stages[2])
        k4 = deriv(q + h * k3[0], v + h * k3[1], *stages[3])
        q = q + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        v, p = v + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]), p + h / 6 * (k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2])
        q /= np.linalg.norm(q)
        Rs[k + 1], vs[k + 1], ps[k + 1] = lie.quat_to_rot(q), v, p
    return Rs, vs, ps
