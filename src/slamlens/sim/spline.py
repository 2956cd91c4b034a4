"""A smooth trajectory fitted to sampled poses (real ground truth) for the replay simulator.

Position: a least-squares B-spline per axis. Orientation: a least-squares B-spline ``s(t)`` through the
quaternion components (signs made continuous first), normalized, ``q(t) = s(t) / |s(t)|``. The default degree is
5 (quintic, C4): the accelerometer needs the second derivative, and with a cubic spline that second derivative
has kinks at every knot which a sampled IMU cannot follow (the noise-free integration error over 10 s drops from
3e-4 m with cubic to 4e-6 m with quintic on V1_02_medium). Knots sit at every ``m``-th sample (``m`` chosen for
``knot_spacing``, at least 4 samples per span), which satisfies the Schoenberg-Whitney conditions even with gaps
in the data and smooths the motion-capture noise. Derivatives:

- velocity and acceleration: the spline's first and second derivatives;
- body angular velocity: ``omega_B = 2 Im(conj(q) * dq/dt)`` with ``dq/dt = (ds/dt - q (q . ds/dt)) / |s|``.
"""

import numpy as np
from scipy.interpolate import make_lsq_spline

from slamlens.lie import rotations_from_quaternions
from slamlens.sim.integrate import quat_mul
from slamlens.sim.kinematics import Kinematics


def continuous_quaternions(q_wxyz):
    """Flip signs so consecutive quaternions are in the same hemisphere (q and -q are the same rotation)."""
    q = np.array(q_wxyz, dtype=float)
    flips = np.cumsum(np.einsum("ij,ij->i", q[1:], q[:-1]) < 0) % 2
    q[1:][flips == 1] *= -1
    return q


class SplineTrajectory:
    """Fit to poses at times ``t`` (s, increasing); evaluate with :meth:`kinematics` inside ``[t_min, t_max]``."""

    def __init__(self, t, p, q_wxyz, knot_spacing=0.1, degree=5):
        t = np.asarray(t, dtype=float)
        if t.size < 8:
            raise ValueError(f"a spline fit needs at least 8 poses, got {t.size}")
        dt = float(np.median(np.diff(t)))
        every = max(4, int(round(knot_spacing / dt)))
        interior = t[every:-every:every] if t.size > 2 * every else np.empty(0)
        knots = np.concatenate([[t[0]] * (degree + 1), interior, [t[-1]] * (degree + 1)])
        self.t_min, self.t_max = float(t[0]), float(t[-1])
        self.position = make_lsq_spline(t, np.asarray(p, dtype=float), knots, k=degree)
        self.rotation = make_lsq_spline(t, continuous_quaternions(q_wxyz), knots, k=degree)
        self.knot_interval = float(np.median(np.diff(interior))) if interior.size > 1 else self.t_max - self.t_min
        fitted = self.kinematics(t)
        self.position_rms = float(np.sqrt(np.mean(np.sum((fitted.p - p) ** 2, axis=1))))
        dots = np.abs(np.einsum("ij,ij->i", self.quaternions(t), np.asarray(q_wxyz, dtype=float)))
        self.rotation_rms = float(np.sqrt(np.mean((2 * np.arccos(np.clip(dots, 0, 1))) ** 2)))

    def quaternions(self, t):
        s = self.rotation(np.asarray(t, dtype=float))
        return s / np.linalg.norm(s, axis=1, keepdims=True)

    def kinematics(self, t):
        t = np.asarray(t, dtype=float)
        if t.size and (t.min() < self.t_min - 1e-9 or t.max() > self.t_max + 1e-9):
            raise ValueError(f"times outside the fitted span [{self.t_min:.3f}, {self.t_max:.3f}] s")
        s, ds = self.rotation(t), self.rotation(t, 1)
        norm = np.linalg.norm(s, axis=1, keepdims=True)
        q = s / norm
        dq = (ds - q * np.einsum("ij,ij->i", q, ds)[:, None]) / norm
        conj = q * np.array([1.0, -1.0, -1.0, -1.0])
        omega = 2 * quat_mul(conj, dq)[:, 1:]
        return Kinematics(t=t, R=rotations_from_quaternions(q), p=self.position(t), v=self.position(t, 1),
                          a=self.position(t, 2), omega=omega)  # fmt: skip
