"""Generated trajectories and run folders for the evaluation tests (no shared data needed)."""

import numpy as np

from slamlens import lie
from slamlens.io.states import NavStates, seconds_to_ns
from slamlens.io.tum import Trajectory

T0_NS = 1_403_715_273_262_142_976  # a EuRoC-like absolute clock, to exercise large timestamps


def smooth_trajectory(n=400, seed=0, rate_hz=20.0):
    """A 3-D figure-eight-like flight with turning attitude; times on the EuRoC clock [s]."""
    rng = np.random.default_rng(seed)
    s = np.arange(n) / rate_hz
    phase = rng.uniform(0, 2 * np.pi, 3)
    p = np.stack([3 * np.sin(0.3 * s + phase[0]), 2 * np.sin(0.6 * s + phase[1]), 0.5 * np.sin(0.2 * s + phase[2])], 1)
    q = np.array([lie.rot_to_quat(lie.so3_exp([0.3 * np.sin(0.5 * x), 0.2 * np.cos(0.4 * x), 0.7 * x])) for x in s])
    t = seconds_to_ns(s, T0_NS).astype(np.float64) * 1e-9
    return Trajectory(t=t, p=p, q_wxyz=q)


def perturbed(trajectory, seed, sigma_p=0.05, sigma_r=0.02):
    """The trajectory with independent Gaussian position and rotation noise per pose."""
    rng = np.random.default_rng(seed)
    p = trajectory.p + rng.normal(scale=sigma_p, size=trajectory.p.shape)
    q = np.array([lie.rot_to_quat(lie.so3_exp(rng.normal(scale=sigma_r, size=3)) @ lie.quat_to_rot(qk))
                  for qk in trajectory.q_wxyz])  # fmt: skip
    return Trajectory(t=trajectory.t.copy(), p=p, q_wxyz=q)


def transformed(trajectory, s, R, t):
    """Every pose mapped by the similarity x -> s R x + t (R applied to attitudes too)."""
    p = s * trajectory.p @ R.T + t
    q = np.array([lie.rot_to_quat(R @ lie.quat_to_rot(qk)) for qk in trajectory.q_wxyz])
    return Trajectory(t=trajectory.t.copy(), p=p, q_wxyz=q)


def states_of(trajectory, seed=0):
    """NavStates with the trajectory's poses and random velocity and biases."""
    rng = np.random.default_rng(seed)
    n = len(trajectory)
    return NavStates(t_ns=seconds_to_ns(trajectory.t), p=trajectory.p.copy(), q_wxyz=trajectory.q_wxyz.copy(),
                     v=rng.normal(size=(n, 3)), b_g=rng.normal(scale=0.01, size=(n, 3)),
                     b_a=rng.normal(scale=0.1, size=(n, 3)))  # fmt: skip
