"""P1 Thm 4.1 (Gauss-Newton step, Alg. 3; on manifolds App. B4 eq. 14): the step from x* lands on
x* [+] (-(J^T J)^{-1} J^T C(x*)) and the information is J^T J, so Sigma = (J^T J)^{-1}, to 1e-9 -- for every
solver path (landmark Schur complement or not, dense or sparse reduced system)."""

import numpy as np
import pytest

from random_problems import block_columns, linear_problem, nonlinear_problem, stacked
from slamlens.cost import storage_plus
from slamlens.solve import Solver, linearize

SOLVERS = {
    "schur_dense": dict(schur_landmarks=True),
    "schur_sparse": dict(schur_landmarks=True, dense_limit=0),
    "plain_dense": dict(schur_landmarks=False),
    "plain_sparse": dict(schur_landmarks=False, dense_limit=0),
}


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("solver", list(SOLVERS))
def test_gn_step_on_a_linear_problem_equals_p1_dense_formula(seed, solver):
    p, kinds, blocks = linear_problem(seed)
    J, C, offsets = stacked(p, kinds, blocks)
    x_star = np.concatenate([p.value(v) for v in sorted(kinds)])
    mu = x_star - np.linalg.solve(J.T @ J, J.T @ C)
    result = Solver(**SOLVERS[solver]).gn_step(p)
    got = np.concatenate([p.value(v) for v in sorted(kinds)])
    np.testing.assert_allclose(got, mu, atol=1e-9, rtol=0)
    assert result.cost_before == pytest.approx(C @ C, rel=1e-12)
    # Linear residuals: one step reaches the minimum, whose cost is C^T (I - J (J^T J)^{-1} J^T) C.
    assert result.cost_after == pytest.approx(C @ C - C @ J @ np.linalg.solve(J.T @ J, J.T @ C), rel=1e-9)


@pytest.mark.parametrize("seed", range(3))
def test_gn_step_information_and_covariance_equal_inverse_of_jtj(seed):
    p, kinds, blocks = linear_problem(seed)
    J, _, offsets = stacked(p, kinds, blocks)
    Sigma = np.linalg.inv(J.T @ J)
    solver = Solver()
    # Covariance recovery at x* (linear: J does not depend on x), for a few variables jointly, in asked order.
    ids = [5, 0, 3]
    cols = np.concatenate([np.arange(offsets[v], offsets[v] + (3 if v % 2 else 2)) for v in ids])
    np.testing.assert_allclose(solver.covariance(p, ids), Sigma[np.ix_(cols, cols)], atol=1e-9, rtol=0)
    np.testing.assert_allclose(Solver(dense_limit=0).covariance(p, ids), Sigma[np.ix_(cols, cols)], atol=1e-9)
    result = solver.gn_step(p, want_information=True)
    assert result.ids == sorted(kinds)
    np.testing.assert_allclose(result.information, J.T @ J, atol=1e-9 * np.abs(J.T @ J).max())
    np.testing.assert_allclose(np.linalg.inv(result.information), Sigma, atol=1e-9)


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("solver", list(SOLVERS))
def test_gn_step_on_a_nonlinear_manifold_problem_equals_p1_formula(seed, solver):
    p = nonlinear_problem(seed)
    ids, offsets, J, C = linearize(p)
    H = J.T @ J
    delta = -np.linalg.solve(H, J.T @ C)
    expected = {}
    for vid in ids:
        cols = block_columns(ids, offsets, p, vid)
        expected[vid] = storage_plus(p.kind(vid), p.value(vid), delta[cols], p.chart(vid))
    result = Solver(**SOLVERS[solver]).gn_step(p, want_information=(solver == "plain_dense"))
    for vid in ids:
        np.testing.assert_allclose(p.value(vid), expected[vid], atol=1e-9, rtol=0, err_msg=f"variable {vid}")
    assert result.step_norm == pytest.approx(np.linalg.norm(delta), rel=1e-9)
    if solver == "plain_dense":
        np.testing.assert_allclose(np.linalg.inv(result.information), np.linalg.inv(H), atol=1e-9)


def test_fixed_variables_are_held_and_get_no_columns():
    p = nonlinear_problem(0)
    before = p.value(1).copy()
    p.set_fixed(1)
    ids, _, J, C = linearize(p)
    assert 1 not in ids
    Solver().gn_step(p)
    np.testing.assert_array_equal(p.value(1), before)


@pytest.mark.parametrize("solver", list(SOLVERS))
def test_covariance_of_poses_through_the_landmark_schur_complement_equals_inverse_of_jtj(solver):
    p = nonlinear_problem(1)
    ids, offsets, J, _ = linearize(p)
    Sigma = np.linalg.inv(J.T @ J)
    asked = [2, 0, 201]
    cols = np.concatenate([block_columns(ids, offsets, p, v) for v in asked])
    np.testing.assert_allclose(Solver(**SOLVERS[solver]).covariance(p, asked), Sigma[np.ix_(cols, cols)], atol=1e-9)


def test_a_reused_sparse_solver_follows_structure_changes():
    # The sparse factorization's symbolic analysis is reused while the pattern stays; it must be redone when a
    # residual or variable goes away (sliding window).
    a, b = nonlinear_problem(2), nonlinear_problem(2)
    sparse, dense = Solver(dense_limit=0), Solver()
    for step in range(4):
        if step == 2:
            for p in (a, b):
                for rid in p.residuals_touching([3]):
                    p.remove_residual(rid)
                p.remove_variable(3)
        sparse.gn_step(a)
        dense.gn_step(b)
        for vid in a.variable_ids():
            np.testing.assert_allclose(a.value(vid), b.value(vid), atol=1e-9)
