"""GTSAM's (Pose3, velocity, ConstantBias) tangent -> slamlens' (dtheta, dv, dp, db_g, db_a) in the traditional
global chart: the analytic map against central differences of GTSAM's own retractions, and a marginal covariance
that survives the round trip prior -> GTSAM -> marginal -> slamlens."""

import numpy as np
import pytest

from slamlens import lie, manifold
from slamlens.peers.covariance import CHART, covariance_to_gtsam, covariance_to_slamlens, gtsam_to_slamlens_jacobian
from slamlens.peers.smoothers import joint_blocks

gtsam = pytest.importorskip("gtsam")


def random_state(rng):
    R = lie.so3_exp(rng.normal(size=3) * 2.0)
    return R, rng.normal(size=3), rng.normal(size=3) * 5, rng.normal(size=3) * 0.01, rng.normal(size=3) * 0.1


def retract_gtsam(state, delta):
    """GTSAM's own retractions of (X, V, B) by a 15-vector in GTSAM key order."""
    R, v, p, b_g, b_a = state
    pose = gtsam.Pose3(gtsam.Rot3(R), p).retract(delta[:6])
    bias = gtsam.imuBias.ConstantBias(b_a, b_g).retract(delta[9:15])
    return pose.rotation().matrix(), v + delta[6:9], pose.translation(), bias.gyroscope(), bias.accelerometer()


def slamlens_error(a, b):
    """a [-] b in slamlens' 15-dim traditional global chart."""
    chart = manifold.nav_bias_chart(CHART)
    as_value = lambda s: (s[0], s[1], s[2], np.concatenate([s[3], s[4]]))  # noqa: E731
    return chart.minus(*as_value(a), *as_value(b))


def test_jacobian_matches_central_differences_of_gtsam_retract(rng):
    h = 1e-6
    for _ in range(10):
        state = random_state(rng)
        J_num = np.zeros((15, 15))
        for i in range(15):
            e = np.zeros(15)
            e[i] = h
            J_num[:, i] = (slamlens_error(retract_gtsam(state, e), state)
                           - slamlens_error(retract_gtsam(state, -e), state)) / (2 * h)  # fmt: skip
        # Central differences of smooth maps with h = 1e-6: truncation ~h^2, round-off ~1e-16/h = 1e-10 (x |p|).
        np.testing.assert_allclose(J_num, gtsam_to_slamlens_jacobian(state[0]), atol=1e-8)


def test_conversion_round_trip_is_exact(rng):
    R = lie.so3_exp(rng.normal(size=3))
    A = rng.normal(size=(15, 15))
    P = A @ A.T
    np.testing.assert_allclose(covariance_to_slamlens(covariance_to_gtsam(P, R), R), P, atol=1e-12)


def test_gtsam_marginal_converted_back_equals_the_prior(rng):
    """A prior stated in slamlens' chart, converted for GTSAM, comes back from ISAM2's joint marginal unchanged."""
    R, v, p, b_g, b_a = random_state(rng)
    A = rng.normal(size=(15, 15)) * 0.1
    P_slamlens = A @ A.T + 1e-3 * np.eye(15)
    P = covariance_to_gtsam(P_slamlens, R)
    keys = [gtsam.symbol("x", 0), gtsam.symbol("v", 0), gtsam.symbol("b", 0)]
    # One factor on all three keys carries the full joint (cross-key blocks included): a linear Gaussian
    # container on (x, v, b) whose information is P^-1.
    graph = gtsam.NonlinearFactorGraph()
    values = gtsam.Values()
    values.insert(keys[0], gtsam.Pose3(gtsam.Rot3(R), p))
    values.insert(keys[1], v)
    values.insert(keys[2], gtsam.imuBias.ConstantBias(b_a, b_g))
    L = np.linalg.cholesky(np.linalg.inv(P)).T  # L^T L = P^-1
    jacobian = gtsam.JacobianFactor(keys[0], L[:, :6], keys[1], L[:, 6:9], keys[2], L[:, 9:], np.zeros(15),
                                    gtsam.noiseModel.Unit.Create(15))  # fmt: skip
    graph.add(gtsam.LinearContainerFactor(jacobian, values))
    isam = gtsam.ISAM2()
    isam.update(graph, values)
    P_back = joint_blocks(isam.jointMarginalCovariance(keys), keys)
    np.testing.assert_allclose(covariance_to_slamlens(P_back, R), P_slamlens, rtol=1e-8, atol=1e-12)
