"""A reference IMU integrator for tests and checks: the true state propagated through the measured samples.

State (R_WB, v, p) with ``dR/dt = R [omega - b_g]x``, ``dv/dt = R (a - b_a) + g``, ``dp/dt = v``, integrated by
classical RK4 over each sample interval. RK4 needs the measurements at mid-interval; they come from cubic
interpolation of the (uniformly spaced) samples, ``(-f[k-1] + 9 f[k] + 9 f[k+1] - f[k+2]) / 16`` (one-sided
quadratic at the ends), so the scheme is fourth order for smooth motion: with noise-free samples of a smooth
trajectory the error is far below any sensor noise, which is what the simulator tests rely on.
"""

import numpy as np

from slamlens import lie


def quat_mul(a, b):
    """Hamilton product of (w, x, y, z) quaternions; works on (4,) or (N, 4) arrays."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    w1, x1, y1, z1 = np.moveaxis(a, -1, 0)
    w2, x2, y2, z2 = np.moveaxis(b, -1, 0)
    return np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2], axis=-1)  # fmt: skip


def _rotate(q, x):
    """R(q / |q|) x, written out (RK4 stages see slightly non-unit quaternions; this is the hot loop)."""
    w, i, j, k = q
    s = 2.0 / (w * w + i * i + j * j + k * k)
    x0, x1, x2 = x
    return np.array([(1 - s * (j * j + k * k)) * x0 + s * (i * j - w * k) * x1 + s * (i * k + w * j) * x2,
                     s * (i * j + w * k) * x0 + (1 - s * (i * i + k * k)) * x1 + s * (j * k - w * i) * x2,
                     s * (i * k - w * j) * x0 + s * (j * k + w * i) * x1 + (1 - s * (i * i + j * j)) * x2])  # fmt: skip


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
    qs, vs, ps = np.empty((n, 4)), np.empty((n, 3)), np.empty((n, 3))
    qs[0], vs[0], ps[0] = q, v, p
    if n < 2:
        return lie.quat_to_rot(q)[None], vs, ps
    w_mid, a_mid = _midpoints(w), _midpoints(a)

    def deriv(q_, v_, w_, a_):
        qw, qx, qy, qz = q_
        dq = 0.5 * np.array([-qx * w_[0] - qy * w_[1] - qz * w_[2], qw * w_[0] + qy * w_[2] - qz * w_[1],
                             qw * w_[1] - qx * w_[2] + qz * w_[0], qw * w_[2] + qx * w_[1] - qy * w_[0]])  # q * (0, w)
        return dq, _rotate(q_, a_) + g, v_

    for k in range(n - 1):
        h = t[k + 1] - t[k]
        k1 = deriv(q, v, w[k], a[k])
        k2 = deriv(q + 0.5 * h * k1[0], v + 0.5 * h * k1[1], w_mid[k], a_mid[k])
        k3 = deriv(q + 0.5 * h * k2[0], v + 0.5 * h * k2[1], w_mid[k], a_mid[k])
        k4 = deriv(q + h * k3[0], v + h * k3[1], w[k + 1], a[k + 1])
        q = q + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        v, p = v + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]), p + h / 6 * (k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2])
        q /= np.linalg.norm(q)
        qs[k + 1], vs[k + 1], ps[k + 1] = q, v, p
    Rs = np.array([lie.quat_to_rot(qk) for qk in qs])
    return Rs, vs, ps
