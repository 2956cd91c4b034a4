"""An analytic motion for IMU tests: constant body rate and constant world acceleration.

R(t) = R0 Exp(w t), v(t) = v0 + a t, p(t) = p0 + v0 t + a t^2 / 2. Its specific force is f_B(t) = R(t)^T (a - g).
Each step's force is sampled where the scheme applies it: mid-step for the default (mid-step attitude) scheme,
at the step's start for Forster's (``at="start"``, scheme "euler"); then Delta R_k M_k f_k = R0^T (a - g) is
constant, so the preintegrated deltas and the IMU residual are zero to round-off on this motion, with no
discretization error.
"""

import numpy as np

from slamlens.lie import so3_exp
from slamlens.cost import nav_state_storage
from slamlens.models import GRAVITY


class ConstantRateMotion:
    def __init__(self, R0=None, p0=(0.0, 0.0, 0.0), v0=(1.0, 0.5, 0.2), omega=(0.3, -0.2, 0.5),
                 accel_world=(0.4, -0.3, 0.2)):
        self.R0 = np.eye(3) if R0 is None else np.asarray(R0, float)
        self.p0, self.v0 = np.asarray(p0, float), np.asarray(v0, float)
        self.omega, self.a = np.asarray(omega, float), np.asarray(accel_world, float)

    def R(self, t):
        return self.R0 @ so3_exp(self.omega * t)

    def v(self, t):
        return self.v0 + self.a * t

    def p(self, t):
        return self.p0 + self.v0 * t + 0.5 * self.a * t * t

    def nav_state(self, t):
        return nav_state_storage(self.R(t), self.v(t), self.p(t))

    def samples(self, t0, t1, dt, bias_gyro=np.zeros(3), bias_accel=np.zeros(3), at="mid"):
        """(dt array, gyro N x 3, accel N x 3) held over the N steps of [t0, t1) with constant biases added; the
        force of a step is its value at the step's middle (``at="mid"``) or start (``at="start"``)."""
        n = int(round((t1 - t0) / dt))
        ts = t0 + dt * (np.arange(n) + {"mid": 0.5, "start": 0.0}[at])
        gyro = np.tile(self.omega + bias_gyro, (n, 1))
        accel = np.array([self.R(t).T @ (self.a - GRAVITY) for t in ts]) + bias_accel
        return np.full(n, dt), gyro, accel
