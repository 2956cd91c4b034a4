"""P1 Thm 4.2 (marginalization step, Alg. 4): eliminating x_M from the residuals touching it leaves the linear
prior whose information is the projector form of eq. (9), H' = J_K^T (I - J_M (J_M^T J_M)^{-1} J_M^T) J_K, and
whose gradient is J_K^T (I - P_M) C_2(x*); on linear problems the remaining cost has the same minimizer over
x_K as the full one (eq. 8). Marginalizing a chain at once equals marginalizing it link by link."""

import numpy as np
import pytest

from random_problems import block_columns, linear_problem, nonlinear_problem, residual_rows, stacked
from slamlens.cost import Problem
from slamlens.solve import Solver, linearize


def projector_form(J2, C2, cols_K, cols_M):
    JK, JM = J2[:, cols_K], J2[:, cols_M]
    P_perp = np.eye(J2.shape[0]) - JM @ np.linalg.solve(JM.T @ JM, JM.T)
    return JK.T @ P_perp @ JK, JK.T @ P_perp @ C2


@pytest.mark.parametrize("seed", range(4))
def test_marginalization_of_a_linear_problem_equals_projector_form_and_keeps_the_minimizer(seed):
    p, kinds, blocks = linear_problem(seed)
    J, C, offsets = stacked(p, kinds, blocks)
    M = [1, 2, 5]  # point3, point2, point3: landmarks are Schur-eliminated inside the step
    touching = [i for i, (ids, _, _) in enumerate(blocks) if set(ids) & set(M)]
    row_of = np.cumsum([0] + [b[1].shape[0] for b in blocks])
    rows = np.concatenate([np.arange(row_of[i], row_of[i + 1]) for i in touching])
    J2, C2 = J[rows], C[rows]
    cols = {v: np.arange(offsets[v], offsets[v] + (3 if v % 2 else 2)) for v in kinds}
    # Full minimizer, restricted to K, before the step changes the problem.
    x_star = np.concatenate([p.value(v) for v in sorted(kinds)])
    x_opt = x_star - np.linalg.solve(J.T @ J, J.T @ C)

    result = Solver().marginalize(p, M)
    K = result.blanket
    cols_K = np.concatenate([cols[v] for v in K])
    cols_M = np.concatenate([cols[v] for v in M])
    H_expected, b_expected = projector_form(J2, C2, cols_K, cols_M)
    np.testing.assert_allclose(result.information, H_expected, atol=1e-9 * max(1, np.abs(H_expected).max()))
    np.testing.assert_allclose(result.gradient, b_expected, atol=1e-9 * max(1, np.abs(b_expected).max()))
    R, r0 = result.sqrt_information, result.r0
    np.testing.assert_allclose(R.T @ R, H_expected, atol=1e-9 * np.abs(H_expected).max())
    np.testing.assert_allclose(R.T @ r0, b_expected, atol=1e-9 * max(1, np.abs(b_expected).max()))
    assert not any(p.has_variable(v) for v in M)

    Solver().gn_step(p)
    for v in sorted(kinds):
        if v in M:
            continue
        np.testing.assert_allclose(p.value(v), x_opt[cols[v]], atol=1e-9, err_msg=f"variable {v}")


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("marginalized", [[0], [100, 101], [200], [2, 100, 300], [400], [401, 1]])
def test_marginalization_of_a_nonlinear_problem_equals_projector_form(seed, marginalized):
    p = nonlinear_problem(seed)
    ids, offsets, J, C = linearize(p)
    rows = residual_rows(p)
    touching = p.residuals_touching(marginalized)
    J2 = np.vstack([J[rows[r]] for r in touching])
    C2 = np.concatenate([C[rows[r]] for r in touching])
    result = Solver().marginalize(p, marginalized)
    cols_K = np.concatenate([block_columns(ids, offsets, p, v) for v in result.blanket])
    cols_M = np.concatenate([np.arange(offsets[ids.index(v)], offsets[ids.index(v)] + d)
                             for v, d in zip(marginalized, [tangent_of(v) for v in marginalized])])
    H_expected, b_expected = projector_form(J2, C2, cols_K, cols_M)
    scale = np.abs(H_expected).max()
    np.testing.assert_allclose(result.information, H_expected, atol=1e-9 * scale)
    np.testing.assert_allclose(result.gradient, b_expected, atol=1e-9 * max(1, np.abs(b_expected).max()))
    prior = p.linear_prior(result.prior)
    assert prior["ids"] == result.blanket
    for v, x in zip(result.blanket, prior["x_star"]):
        np.testing.assert_array_equal(x, p.value(v))  # linearized at the current values
    # The prior evaluates to r0 at x* with Jacobian R there: it is the linearization of eq. (9).
    r, jac = p.evaluate(result.prior)
    np.testing.assert_allclose(r, result.r0, atol=1e-12)
    np.testing.assert_allclose(np.hstack(jac), result.sqrt_information, atol=1e-12)


def tangent_of(vid):
    return {400: 9, 401: 6}.get(vid, 6 if vid < 100 else (3 if vid < 300 else 2))


def unicycle_chain(n=5):
    p = Problem()
    for i in range(n):
        p.add_variable(i, "pose2", [i * 1.0, 0.1 * i, 0.2 * i])
    p.add_variable(50, "point2", [2.0, 3.0])
    p.add_prior(0, [0.0, 0.0, 0.0], np.diag([10.0, 10.0, 30.0]))
    for i in range(n - 1):
        p.add_residual("planar_unicycle", [i, i + 1], v=1.0, omega=0.2, dt=1.0, sqrt_information=np.diag([4.0, 4.0, 9.0]))
    for i in range(n):
        p.add_residual("planar_point_body", [i, 50], z=[2.0 - 0.9 * i, 2.5], sqrt_information=3 * np.eye(2))
    return p


def test_marginalizing_a_chain_in_one_step_equals_marginalizing_it_link_by_link():
    at_once = unicycle_chain()
    one = Solver().marginalize(at_once, [0, 1, 2])
    stepwise = unicycle_chain()
    solver = Solver()
    solver.marginalize(stepwise, [0])
    solver.marginalize(stepwise, [1])
    last = solver.marginalize(stepwise, [2])
    assert one.blanket == last.blanket == [3, 50]
    np.testing.assert_allclose(last.information, one.information, atol=1e-9 * np.abs(one.information).max())
    np.testing.assert_allclose(last.gradient, one.gradient, atol=1e-9 * max(1, np.abs(one.gradient).max()))
    # Same remaining cost: the same GN step.
    Solver().gn_step(at_once)
    Solver().gn_step(stepwise)
    for v in (3, 4, 50):
        np.testing.assert_allclose(stepwise.value(v), at_once.value(v), atol=1e-9)


def test_marginalizing_everything_a_residual_touches_leaves_no_prior():
    p = unicycle_chain(2)
    result = Solver().marginalize(p, [0, 1, 50])
    assert result.blanket == [] and result.prior == -1 and p.num_residuals == 0 and p.num_variables == 0


def test_fixed_variables_are_constants_when_marginalized_and_kept_in_the_blanket_prior():
    # Fixed blanket member: the prior still covers it (it may be unfixed later); fixed marginalized variable:
    # its residuals are conditioned on its value.
    p = unicycle_chain(4)
    p.set_fixed(2)
    result = Solver().marginalize(p, [1])
    assert result.blanket == [0, 2, 50]
    assert result.information.shape == (8, 8)
    q = unicycle_chain(4)
    q.set_fixed(1)
    ids, offsets, J, C = linearize(q)
    rows = residual_rows(q)
    J2 = np.vstack([J[rows[r]] for r in q.residuals_touching([1])])
    r = Solver().marginalize(q, [1])
    assert r.blanket == [0, 2, 50] and not q.has_variable(1)
    cols = np.concatenate([block_columns(ids, offsets, q, v) for v in r.blanket])
    # Nothing to eliminate: the prior carries J_K^T J_K of the residuals that touched the fixed variable.
    np.testing.assert_allclose(r.information, J2[:, cols].T @ J2[:, cols], atol=1e-12)
