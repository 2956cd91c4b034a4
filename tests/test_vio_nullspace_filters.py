"""The consistent variants of the filter presets keep the unobservable directions unobservable through the C++
problem and solver (tests/test_vio_nullspace.py does the same for the smoothers' marginalization).

On the four-state window of vio_window.py, through cost.Problem and solve.Solver as the engine does it:

- ekf / iekf / swf: marginalize the oldest state (NavState_0, Bias_0);
- msckf / imsckf: that, then the pose clone of state 1 (Problem.split_nav_state into Pose + Velocity, and the
  velocity and bias marginalized, running_cost_clones.cpp), in the right-invariant chart an SE(3) pose with a
  right-invariant error (the decoupled right-invariant MSCKF's clones, cost/split_nav_state_residual.hpp).

Then the remaining estimates drift along the unobservable directions and off them (P2's s1 -> s2) and the
information N^T H N of the solver's normal equations on yaw and the translations is read. The consistent
variants are the settings `slamlens compare` crosses: right_invariant (the chart, P2 eq. 25's identity IMU
Jacobians and P2 eq. 18's fixed prior Jacobian) and fej=on (first-estimate Jacobians with Forster's body-frame
IMU error). The traditional chart with exact Jacobians, P1's default, gains yaw information: the test can fail.
"""

import numpy as np
import pytest

from slamlens.cost import split_nav_state
from slamlens.lie import so3_hat
from slamlens.models import GRAVITY
from slamlens.solve import Solver
from vio_window import SETUPS, Window

POSE1, VELOCITY1 = 100, 101
NAV1, BIAS1 = 2, 3
ZERO_INFO = 1e-4  # round-off of N^T H N with |H| ~ 1e10 (tests/test_vio_nullspace.py)
VARIANTS = {  # name: (vio_window setup, first-estimate Jacobians, fixed prior Jacobian)
    "right_invariant": ("right_invariant_identity", False, True),
    "fej_body": ("body_exact", True, False),
    "traditional": ("traditional_exact", False, False),
}


def _marginalize(p, ids, fej, fixed):
    """The engine's marginalization: with FEJ, the variables the new prior holds keep their values of now for every
    later Jacobian."""
    result = Solver().marginalize(p, ids, first_estimate_jacobians=fej, fixed_prior_jacobian=fixed)
    if fej:
        for i in result.blanket:
            if p.first_estimate(i) is None:
                p.set_first_estimate(i)


def _pose_nullspace(chart, R, p):
    """N of a Pose (dtheta, dp) with storage rotation ``R`` and position ``p``: yaw about gravity and the
    translations (P2 eq. 36 / 51's pose rows; only p enters)."""
    g = GRAVITY / np.linalg.norm(GRAVITY)
    N = np.zeros((6, 4))
    N[0:3, 0] = g
    N[3:6, 1:4] = np.eye(3)
    if chart == "traditional_global":
        N[3:6, 0] = -so3_hat(p) @ g
    return N


def information_after_marginalization(variant, clone, noise=1e-2):
    """diag(N^T H N) on (yaw, x, y, z) after the filter's marginalization(s) and the drift to s2."""
    setup, fej, fixed = VARIANTS[variant]
    win = Window(*SETUPS[setup])
    p = win.problem()
    _marginalize(p, [0, 1], fej, fixed)
    if clone:
        p.split_nav_state(NAV1, POSE1, VELOCITY1)
        _marginalize(p, [VELOCITY1, BIAS1], fej, fixed)
    keep = {0, 1} | ({BIAS1} if clone else set())
    win.move_estimates(np.random.default_rng(5), keep=keep, noise=noise)
    for i in range(len(win.values)):
        if p.has_variable(i):
            p.set_value(i, win.values[i])
    if clone:  # Pose storage: the NavState's R and p (cost/split_nav_state_residual.cpp)
        p.set_value(POSE1, np.concatenate([win.values[NAV1][:9], win.values[NAV1][12:]]))
    ids, offsets, H = Solver().information(p)
    # N where each variable's Jacobians are evaluated: its first estimate (FEJ) or its value (P2 Supp. A).
    for i in range(len(win.values)):
        if p.has_variable(i) and p.first_estimate(i) is not None:
            win.values[i] = np.asarray(p.first_estimate(i))
    ends = list(offsets[1:]) + [H.shape[0]]
    N = np.zeros((H.shape[0], 4))
    full = win.nullspace()
    win_off = win.offsets()
    for i, start, end in zip(ids, offsets, ends):
        if i == POSE1:
            pose = np.asarray(p.first_estimate(i) if p.first_estimate(i) is not None else p.value(i))
            N[start:end] = _pose_nullspace(win.chart, pose[:9], pose[9:])
        else:
            N[start:end] = full[win_off[i]:win_off[i + 1]]
    return np.einsum("ij,ik,kj->j", N, H, N)


# noise = 0: the estimates drift exactly along the unobservable directions; 1e-2: also off them.
@pytest.mark.parametrize("noise", [0.0, 1e-2])
@pytest.mark.parametrize("clone", [False, True], ids=["ekf_swf", "msckf_clone"])
@pytest.mark.parametrize("variant", ["right_invariant", "fej_body"])
def test_consistent_filter_variants_keep_yaw_and_translation_unobservable(variant, clone, noise):
    info = information_after_marginalization(variant, clone, noise)
    assert np.abs(info).max() < ZERO_INFO


@pytest.mark.parametrize("noise", [0.0, 1e-2])
@pytest.mark.parametrize("clone", [False, True], ids=["ekf_swf", "msckf_clone"])
def test_the_traditional_chart_gains_yaw_information(clone, noise):
    info = information_after_marginalization("traditional", clone, noise)
    assert info[0] > 10.0
    assert np.abs(info[1:]).max() < ZERO_INFO  # translations stay unobservable (N_t constant, P2 eq. 36)
