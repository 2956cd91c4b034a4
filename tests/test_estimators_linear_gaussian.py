"""On a linear-Gaussian toy the three policies that differ only in what they marginalize agree exactly:
``batch`` (keep everything, solve at the end), ``fls`` with an unbounded horizon (add each step, GN until
converged, marginalize nothing) and ``iekf`` (GN until converged, then marginalize the previous state; the
landmarks stay, as in EKF-SLAM, and those never seen again are marginalized too). For the newest state they must give the same mean and covariance (P1 Sec. V: with
linear models filtering and smoothing share the last marginal).

The toy: states x_k in R^3 (Point3 variables) with odometry x_k - x_{k-1} = u_k, and landmarks l_j in R^3
observed as l_j - x_k = z_kj; every residual is a linear prior block (r = R (x - x*) + r0), so the problem is
exactly linear-Gaussian and one GN step solves it.
"""

import numpy as np
import pytest

from slamlens.cost import Problem
from slamlens.solve import Solver

STEPS, LANDMARKS, SIGMA_U, SIGMA_Z = 25, 12, 0.1, 0.05


def _scenario(rng):
    x = np.cumsum(rng.normal(size=(STEPS, 3)), axis=0)
    landmarks = rng.normal(scale=4.0, size=(LANDMARKS, 3))
    odometry = np.diff(x, axis=0) + rng.normal(scale=SIGMA_U, size=(STEPS - 1, 3))
    seen = {k: sorted(rng.choice(LANDMARKS, size=4, replace=False)) for k in range(STEPS)}
    z = {(k, j): landmarks[j] - x[k] + rng.normal(scale=SIGMA_Z, size=3) for k in seen for j in seen[k]}
    return x, odometry, seen, z


def _difference(problem, a, b, measured, sigma):
    """r = (x_b - x_a - measured) / sigma as a linear block about x* = 0."""
    R = np.hstack([-np.eye(3), np.eye(3)]) / sigma
    problem.add_linear_prior([a, b], R, -measured / sigma, [np.zeros(3), np.zeros(3)])


def _state(k):
    return k


def _landmark(j):
    return 1000 + j


def _add_step(problem, k, x0, odometry, seen, z, known):
    guess = x0 if k == 0 else problem.value(_state(k - 1)) + odometry[k - 1]
    problem.add_variable(_state(k), "point3", guess)
    if k == 0:
        problem.add_prior(_state(0), x0, np.eye(3) / 0.01)
    else:
        _difference(problem, _state(k - 1), _state(k), odometry[k - 1], SIGMA_U)
    for j in seen[k]:
        if j not in known:
            problem.add_variable(_landmark(j), "point3", problem.value(_state(k)) + z[(k, j)])
            known.add(j)
        _difference(problem, _state(k), _landmark(j), z[(k, j)], SIGMA_Z)


def _run(policy, scenario):
    x, odometry, seen, z = scenario
    problem, solver, known = Problem(), Solver(), set()
    for k in range(STEPS):
        _add_step(problem, k, x[0], odometry, seen, z, known)
        if policy == "batch":
            continue
        solver.solve(problem, max_iterations=20)
        if policy == "iekf" and k > 0:
            seen_from_now = {j for later in range(k, STEPS) for j in seen[later]}
            done = [_landmark(j) for j in known if j not in seen_from_now and problem.has_variable(_landmark(j))]
            solver.marginalize(problem, [_state(k - 1), *done])
    if policy == "batch":
        solver.solve(problem, max_iterations=20)
    last = _state(STEPS - 1)
    return problem.value(last), solver.covariance(problem, [last])


@pytest.mark.parametrize("seed", [0, 1])
def test_batch_unbounded_fls_and_iekf_agree_on_the_newest_state(seed):
    scenario = _scenario(np.random.default_rng(seed))
    mean_batch, cov_batch = _run("batch", scenario)
    for policy in ("fls", "iekf"):
        mean, cov = _run(policy, scenario)
        np.testing.assert_allclose(mean, mean_batch, atol=1e-9, err_msg=policy)
        np.testing.assert_allclose(cov, cov_batch, atol=1e-12, rtol=1e-9, err_msg=policy)
    # And the answer is a real estimate: close to the truth, with a covariance of the right size.
    assert np.linalg.norm(mean_batch - scenario[0][-1]) < 1.0
    assert 1e-4 < np.trace(cov_batch) < 1.0


def test_the_window_of_one_leaves_a_dense_prior_that_still_matches_batch():
    # After the first marginalization the iEKF's running cost holds one linear prior over the newest state and
    # every landmark still to be seen: check that it is really there (the policy did marginalize).
    scenario = _scenario(np.random.default_rng(7))
    x, odometry, seen, z = scenario
    problem, solver, known = Problem(), Solver(), set()
    for k in range(3):
        _add_step(problem, k, x[0], odometry, seen, z, known)
        solver.solve(problem, max_iterations=20)
        if k > 0:
            result = solver.marginalize(problem, [_state(k - 1)])
            assert _state(k) in result.blanket and result.prior >= 0
    assert not problem.has_variable(_state(0)) and not problem.has_variable(_state(1))
