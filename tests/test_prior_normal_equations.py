"""Linear priors enter the normal equations from their cached information Lambda = R^T R
(solve/prior_normal_equations.cpp) instead of their Jacobian R D: the sums must equal J^T J and J^T C of the
stacked Jacobian (solve.linearize, which goes through ResidualLinearizer) to round-off, for priors away from their
linearization point (D_k != I), under a robust loss, and with first-estimate Jacobians."""

import numpy as np
import pytest

from random_problems import nonlinear_problem
from slamlens import lie
from slamlens.cost import Problem, pose_storage
from slamlens.solve import Solver, linearize


def assert_normal_equations_match(p):
    ids, offsets, J, C = linearize(p)
    got_ids, got_offsets, H = Solver(schur_landmarks=False).information(p)
    assert list(got_ids) == list(ids) and list(got_offsets) == list(offsets)
    scale = np.abs(J.T @ J).max()
    np.testing.assert_allclose(H, J.T @ J, atol=1e-12 * scale, rtol=0)
    # The gradient, seen through one Gauss-Newton step on the full system (no landmark elimination).
    expected = -np.linalg.solve(J.T @ J, J.T @ C)
    result = Solver(schur_landmarks=False).gn_step(p, want_information=True)
    np.testing.assert_allclose(result.information, J.T @ J, atol=1e-12 * scale, rtol=0)
    assert result.step_norm == pytest.approx(np.linalg.norm(expected), rel=1e-9)


@pytest.mark.parametrize("seed", range(3))
def test_prior_terms_equal_stacked_jacobian_products(seed):
    assert_normal_equations_match(nonlinear_problem(seed))


@pytest.mark.parametrize("loss", ["huber", "cauchy"])
def test_prior_terms_under_a_robust_loss(loss):
    p = nonlinear_problem(0)
    rng = np.random.default_rng(5)
    R = np.asarray(lie.so3_exp(rng.normal(size=3)))
    mean = pose_storage(R, rng.normal(size=3))
    p.add_prior(1, mean, 4 * np.eye(6), loss=loss, loss_scale=0.5)  # far from the value: the loss is active
    assert_normal_equations_match(p)


def test_prior_terms_with_first_estimate_jacobians():
    p = nonlinear_problem(1)
    # One variable with a first estimate away from the prior's x*, one exactly at its value.
    rng = np.random.default_rng(2)
    fe = p.value(400).copy()
    fe[:9] = (np.asarray(lie.so3_exp(0.02 * rng.normal(size=3))) @ fe[:9].reshape(3, 3, order="F")).ravel(order="F")
    p.set_first_estimate(400, fe)
    p.set_first_estimate(0)
    assert_normal_equations_match(p)


def test_step_covariance_is_the_inverse_information_at_the_steps_linearization_point():
    p = nonlinear_problem(2)
    ids, offsets, J, _ = linearize(p)  # at x*, before the step
    Sigma = np.linalg.inv(J.T @ J)
    asked = [400, 401, 0]
    cols = np.concatenate([np.arange(offsets[ids.index(v)], offsets[ids.index(v)] + d)
                           for v, d in zip(asked, (9, 6, 6))])  # fmt: skip
    solver = Solver()
    solver.gn_step(p)
    # From the step's factorization: the information at x*, not at the new values.
    np.testing.assert_allclose(solver.step_covariance(p, asked), Sigma[np.ix_(cols, cols)], atol=1e-9, rtol=0)
    at_new_values = Solver().covariance(p, asked)
    assert np.abs(at_new_values - Sigma[np.ix_(cols, cols)]).max() > 1e-6  # the two differ on this problem
    # Once the problem changed (or anything else used the solver), it is covariance() at the current values.
    p.remove_residual(p.residual_ids()[-1])
    np.testing.assert_allclose(solver.step_covariance(p, asked), Solver().covariance(p, asked), atol=1e-12)


@pytest.mark.parametrize("schur", [True, False])
def test_sparse_and_dense_reduced_systems_take_the_same_damped_step(schur):
    # The sparse path's block storage (solve/block_sparse_matrix.hpp), Levenberg-Marquardt damping included.
    values = {}
    for dense_limit in (1000, 0):
        p = nonlinear_problem(1)
        solver = Solver(schur_landmarks=schur, dense_limit=dense_limit)
        solver.damping = 1e-2
        assert solver.lm_step(p).accepted
        values[dense_limit] = np.concatenate([p.value(v) for v in p.variable_ids()])
    np.testing.assert_allclose(values[0], values[1000], atol=1e-10, rtol=0)


def chain_problem(n_poses, band, seed=0, long_track=False):
    """Poses in a row, each landmark seen by `band` consecutive poses: a block-banded reduced system; with
    `long_track`, one more landmark seen by poses 2 and n_poses - 3 (one tall column in the profile)."""
    rng = np.random.default_rng(seed)
    p = Problem()
    for i in range(n_poses):
        R = np.asarray(lie.so3_exp(0.1 * rng.normal(size=3)))
        p.add_variable(i, "pose", pose_storage(R, [0.5 * i, 0.0, 0.0] + 0.01 * rng.normal(size=3)))
        p.add_prior(i, pose_storage(R, [0.5 * i, 0.0, 0.0]), np.eye(6))
    for j in range(2 * n_poses):
        f = np.array([0.25 * j, 2.0, 3.0]) + rng.normal(size=3)
        p.add_variable(1000 + j, "point3", f + 0.05 * rng.normal(size=3))
        first = min(j // 2, n_poses - band)
        for i in range(first, first + band):
            p.add_residual("relative_position", [i, 1000 + j], z=rng.normal(size=3) + f, sqrt_information=10 * np.eye(3))
    if long_track:
        p.add_variable(5000, "point3", [1.0, 2.0, 3.0])
        for i in (2, n_poses - 3):
            p.add_residual("relative_position", [i, 5000], z=rng.normal(size=3), sqrt_information=10 * np.eye(3))
    return p


@pytest.mark.parametrize("band,long_track", [(3, False), (3, True), (40, False)])  # narrow, one tall column, full
def test_envelope_cholesky_of_the_sparse_path_equals_the_dense_solve(band, long_track):
    # 40 poses: 240 reduced unknowns, five panels of the blocked envelope factorization.
    steps, covariances = {}, {}
    for dense_limit in (1000, 0):
        p = chain_problem(40, band, long_track=long_track)
        solver = Solver(dense_limit=dense_limit)
        covariances[dense_limit] = solver.covariance(p, [0, 17, 39])
        solver.gn_step(p)
        steps[dense_limit] = np.concatenate([p.value(v) for v in p.variable_ids()])
    np.testing.assert_allclose(steps[0], steps[1000], atol=1e-10, rtol=0)
    np.testing.assert_allclose(covariances[0], covariances[1000], atol=1e-12, rtol=0)
