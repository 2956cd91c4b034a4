"""Every analytic Jacobian of the cost layer's residuals equals central differences (DESIGN.md Sec. 6):
P1's planar unicycle and point observations, the 3-D relative-position residual in every chart, and the
(nonlinear) prior on every variable kind and chart, whose Jacobian S D uses d(x [-] x0)/dx."""

import numpy as np
import pytest

from slamlens import lie
from slamlens.cost import Problem, nav_state_storage, pose_storage

CHARTS = ["traditional_global", "traditional_local", "right_invariant"]
# Central differences with eps = 1e-6 on O(1) residuals are accurate to ~1e-9; 1e-7 leaves margin for the
# curvature of the exponential maps.
TOL = 1e-7


def assert_jacobians_match(problem, rid):
    _, analytic = problem.evaluate(rid)
    numeric = problem.numerical_jacobians(rid)
    for a, n in zip(analytic, numeric):
        np.testing.assert_allclose(a, n, atol=TOL, rtol=0)


@pytest.mark.parametrize("frame", ["body", "world"])
def test_planar_point_observation_jacobians_match_central_differences(frame):
    rng = np.random.default_rng(1)
    p = Problem()
    p.add_variable(0, "pose2", [0.3, -0.2, 0.7])
    p.add_variable(1, "point2", [2.0, 1.5])
    S = np.linalg.cholesky(np.linalg.inv(np.diag([0.1, 0.2]) ** 2)).T
    rid = p.add_residual(f"planar_point_{frame}", [0, 1], z=rng.normal(size=2), sqrt_information=S)
    assert_jacobians_match(p, rid)


def test_planar_unicycle_jacobians_match_central_differences():
    p = Problem()
    p.add_variable(0, "pose2", [0.3, -0.2, 0.7])
    p.add_variable(1, "pose2", [1.1, 0.4, 0.9])
    S = np.array([[5.0, 0.3, 0.1], [0.0, 4.0, 0.2], [0.0, 0.0, 10.0]])
    rid = p.add_residual("planar_unicycle", [0, 1], v=1.3, omega=0.2, dt=0.5, sqrt_information=S)
    assert_jacobians_match(p, rid)


@pytest.mark.parametrize("chart", CHARTS)
def test_relative_position_jacobians_match_central_differences_in_every_chart(chart):
    rng = np.random.default_rng(2)
    p = Problem()
    R = np.asarray(lie.so3_exp(rng.normal(size=3)))
    p.add_variable(0, "pose", pose_storage(R, rng.normal(size=3)), chart=chart)
    p.add_variable(1, "point3", rng.normal(size=3) * 3)
    rid = p.add_residual("relative_position", [0, 1], z=rng.normal(size=3), sqrt_information=np.diag([2.0, 3.0, 4.0]))
    assert_jacobians_match(p, rid)


def random_value(kind, rng):
    if kind == "nav_state":
        return nav_state_storage(np.asarray(lie.so3_exp(rng.normal(size=3))), rng.normal(size=3), rng.normal(size=3))
    if kind == "pose":
        return pose_storage(np.asarray(lie.so3_exp(rng.normal(size=3))), rng.normal(size=3))
    if kind == "pose2":
        return np.array([rng.normal(), rng.normal(), rng.uniform(-3, 3)])
    return rng.normal(size={"bias": 6, "point3": 3, "inverse_depth": 3, "point2": 2}[kind])


TANGENT = {"nav_state": 9, "pose": 6, "bias": 6, "point3": 3, "inverse_depth": 3, "pose2": 3, "point2": 2}


@pytest.mark.parametrize("kind", list(TANGENT))
@pytest.mark.parametrize("chart", CHARTS)
def test_prior_jacobians_match_central_differences_for_every_kind_and_chart(kind, chart):
    if chart == "right_invariant" and kind not in ("nav_state", "pose"):
        chart = "traditional_global"  # vector kinds have one (additive) chart
    rng = np.random.default_rng(3)
    p = Problem()
    p.add_variable(0, kind, random_value(kind, rng), chart=chart)
    d = TANGENT[kind]
    S = np.triu(rng.normal(size=(d, d))) + 3 * np.eye(d)
    rid = p.add_prior(0, random_value(kind, rng), S)
    assert_jacobians_match(p, rid)
