"""The first-order chart change of a covariance is the Jacobian of delta_B(delta_A) at zero (central differences)."""

import itertools

import numpy as np
import pytest
from numdiff import central_jacobian

from slamlens import lie
from slamlens.eval.chart_conversion import chart_change_jacobian, convert_covariance
from slamlens.eval.state_error import state_errors
from slamlens.io.states import NavStates
from slamlens.manifold import CHART_KINDS, nav_bias_chart

R = lie.so3_exp([0.3, -1.1, 0.6])
V = np.array([1.2, -0.4, 0.3])
P = np.array([3.0, 1.5, -2.0])
B = np.array([0.01, -0.02, 0.005, 0.1, -0.05, 0.2])


def states(R_, v, p, b):
    return NavStates(np.array([0]), p[None], lie.rot_to_quat(R_)[None], v[None], b[None, :3], b[None, 3:])


def delta_in(to_chart, from_chart, d):
    """delta_to of the truth est [+]_from d."""
    R_, v, p, b = nav_bias_chart(from_chart).plus(R, V, P, B, d)
    return state_errors(states(R_, v, p, b), states(R, V, P, B), to_chart)[0]


@pytest.mark.parametrize("from_chart,to_chart", list(itertools.permutations(CHART_KINDS, 2)))
def test_chart_change_is_the_derivative(from_chart, to_chart):
    numerical = central_jacobian(lambda d: delta_in(to_chart, from_chart, d), np.zeros(15), eps=1e-6)
    # Central differences with eps = 1e-6: truncation ~eps^2 and rounding ~1e-16/eps, so 1e-8 is a safe bound.
    np.testing.assert_allclose(chart_change_jacobian(from_chart, to_chart, R, V, P), numerical, atol=1e-8)


def test_round_trip_and_nees_invariance():
    rng = np.random.default_rng(0)
    A = rng.normal(size=(15, 15))
    cov = A @ A.T
    there = convert_covariance(cov, "right_invariant", "traditional_local", R, V, P)
    back = convert_covariance(there, "traditional_local", "right_invariant", R, V, P)
    np.testing.assert_allclose(back, cov, rtol=1e-10, atol=1e-10)
    d = rng.normal(size=15)
    T = chart_change_jacobian("right_invariant", "traditional_local", R, V, P)
    # A linear change of coordinates leaves the full-state NEES unchanged.
    assert d @ np.linalg.solve(cov, d) == pytest.approx((T @ d) @ np.linalg.solve(there, T @ d), rel=1e-9)
