"""Gauss-Newton and Levenberg-Marquardt until converged reach the same minimum (gradient J^T C = 0), with the
stopping reason reported; LM rejects cost-increasing steps and restores the values."""

import numpy as np
import pytest

from random_problems import linear_problem, nonlinear_problem
from slamlens.solve import Solver, linearize


@pytest.mark.parametrize("method", ["gn", "lm"])
def test_solve_until_converged_reaches_a_stationary_point(method):
    p = nonlinear_problem(5)
    # This problem has large residuals, so Gauss-Newton converges only linearly: ask for a tiny step.
    summary = Solver().solve(p, method=method, max_iterations=300, step_tolerance=1e-9, relative_cost_tolerance=0.0)
    assert summary.converged, summary.reason
    assert summary.reason in ("step", "cost")  # "cost": no decrease left above round-off
    assert summary.final_cost <= summary.initial_cost
    _, _, J, C = linearize(p)
    # At a minimum of c = ||C||^2 the gradient J^T C vanishes; 1e-6 against O(10) entries of J^T J.
    assert np.abs(J.T @ C).max() < 1e-6


def test_gn_and_lm_agree_on_the_minimum():
    a, b = nonlinear_problem(6), nonlinear_problem(6)
    Solver().solve(a, method="gn")
    Solver().solve(b, method="lm", max_iterations=200)
    for vid in a.variable_ids():
        np.testing.assert_allclose(a.value(vid), b.value(vid), atol=1e-7)


def test_lm_rejects_a_step_that_increases_the_cost_and_restores_the_values():
    p = nonlinear_problem(7)
    solver = Solver()
    Solver().solve(p)  # at the minimum, any further step cannot decrease the cost by more than round-off
    before = {v: p.value(v).copy() for v in p.variable_ids()}
    solver.damping = 1e-12
    results = [solver.lm_step(p) for _ in range(3)]
    for r in results:
        assert r.cost_after <= r.cost_before
        if not r.accepted:
            for v in p.variable_ids():
                np.testing.assert_array_equal(p.value(v), before[v])


def test_max_iterations_is_reported():
    p = nonlinear_problem(8)
    summary = Solver().solve(p, max_iterations=1, step_tolerance=0.0, relative_cost_tolerance=0.0)
    assert not summary.converged and summary.reason == "max_iterations" and summary.iterations == 1


@pytest.mark.parametrize("method", ["gn", "lm"])
def test_predicted_decrease_is_exact_on_a_linear_problem(method):
    # c(x + d) = c + 2 b^T d + d^T H d holds exactly for linear residuals, damped or not, so the model's prediction
    # (-b^T d + d^T Lambda d, Landmarks eliminated by the Schur complement included) is the actual decrease.
    p, _, _ = linear_problem(3)
    solver = Solver()
    solver.damping = 0.5  # far from Gauss-Newton: the damping term of the prediction matters
    r = solver.gn_step(p) if method == "gn" else solver.lm_step(p)
    assert r.accepted
    decrease = r.cost_before - r.cost_after
    assert decrease > 1.0
    assert abs(r.predicted_decrease - decrease) <= 1e-10 * r.cost_before


def test_model_tolerance_stops_a_linear_problem_after_one_step():
    a, _, _ = linear_problem(4)
    b, _, _ = linear_problem(4)
    plain = Solver().solve(a)
    by_model = Solver().solve(b, model_tolerance=1e-9)
    assert plain.iterations == 2 and plain.reason in ("cost", "step")  # the second step confirms the minimum
    assert by_model.iterations == 1 and by_model.reason == "model" and by_model.converged
    for vid in a.variable_ids():
        np.testing.assert_allclose(a.value(vid), b.value(vid), atol=1e-12)
