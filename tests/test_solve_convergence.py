"""Gauss-Newton and Levenberg-Marquardt until converged reach the same minimum (gradient J^T C = 0), with the
stopping reason reported; LM rejects cost-increasing steps and restores the values."""

import numpy as np
import pytest

from random_problems import linear_problem, nonlinear_problem
from slamlens.cost import Problem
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


def test_converged_solves_do_not_grow_the_damping_the_next_solve_starts_from():
    # An engine solves once per frame with one solver, whose LM damping carries over. At a minimum the steps are
    # rejected by round-off; were each such rejection to grow the damping tenfold, a stretch of converged frames
    # (an IMU-only stand-still) would leave a damping so large that the first real measurement moved nothing and
    # the solve reported "converged".
    p = nonlinear_problem(9)
    solver = Solver()
    solver.solve(p, method="lm", max_iterations=200, relative_cost_tolerance=0.0)
    damping = solver.damping
    for _ in range(40):
        summary = solver.solve(p, method="lm")
        assert summary.converged, summary.reason
    assert solver.damping <= damping
    # New information (here: moved values) after the converged solves is solved as by a solver that never saw
    # them.
    fresh, fresh_solver = nonlinear_problem(9), Solver()
    fresh_solver.damping = damping
    for v in p.variable_ids():
        p.set_value(v, p.value(v) + 0.05)
        fresh.set_value(v, p.value(v))
    moved = solver.solve(p, method="lm", max_iterations=50)
    assert moved.iterations > 1 and moved.final_cost < moved.initial_cost
    fresh_solver.solve(fresh, method="lm", max_iterations=50)
    for v in p.variable_ids():
        np.testing.assert_allclose(p.value(v), fresh.value(v), atol=1e-9)


def test_single_levenberg_marquardt_steps_at_a_minimum_do_not_grow_the_damping():
    # The engine's one-step mode (gauss_newton=one, solver=lm) takes one step per frame; at a minimum each is
    # rejected by round-off and must not grow the damping the next frame's step is taken with.
    p = nonlinear_problem(9)
    solver = Solver()
    solver.solve(p, method="lm", max_iterations=200, relative_cost_tolerance=0.0)
    damping = solver.damping
    rejected = 0
    for _ in range(40):
        rejected += not solver.lm_step(p).accepted
    assert rejected > 0 and solver.damping <= damping
    # A real rejection still grows it: far from the minimum the undamped step overshoots (the model promised a
    # decrease of the cost's own size).
    for v in p.variable_ids():
        p.set_value(v, p.value(v) + 10.0)
    solver.damping = 1e-12
    r = solver.lm_step(p)
    assert not r.accepted and r.predicted_decrease > 0.5 * r.cost_before
    assert solver.damping == pytest.approx(1e-11)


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


def huber_problem(seed):
    """Linear residuals under a Huber loss (scale 1): point3 variables, each with three priors of which one sits
    far (8 sigma) from the others, so its residual is beyond the loss's scale before and after a step, tied by
    linear priors between neighbours."""
    rng = np.random.default_rng(seed)
    p = Problem()
    for vid in range(4):
        p.add_variable(vid, "point3", rng.normal(size=3))
        for k in range(3):
            mean = rng.normal(size=3) + (8.0 if k == 0 else 0.0)
            p.add_prior(vid, mean, np.eye(3), loss="huber", loss_scale=1.0)
    for vid in range(3):
        A = np.hstack([np.eye(3), -np.eye(3)])
        p.add_linear_prior([vid, vid + 1], A, 0.1 * rng.normal(size=3), [np.zeros(3), np.zeros(3)])
    return p


def test_the_irls_model_predicts_a_robust_step_on_linear_residuals():
    # With the weights frozen at x*, linear residuals make the weighted model exact: what the actual decrease has
    # beyond it is the loss's own curvature, robust_gap.
    r = Solver().gn_step(huber_problem(1))
    decrease = r.cost_before - r.cost_after
    assert r.robust_gap > 1e-3 * r.cost_before  # the loss's curvature is at work here
    assert abs(decrease - r.robust_gap - r.predicted_decrease) <= 1e-10 * r.cost_before


def test_the_reweighting_gain_bounds_what_the_next_step_predicts():
    solver, p = Solver(), huber_problem(2)
    first = solver.gn_step(p)
    second = solver.gn_step(p)
    assert first.reweighting_gain > 0.0
    assert 0.0 < second.predicted_decrease <= first.reweighting_gain * (1.0 + 1e-9)


def test_a_robust_step_is_converged_by_the_model_test_only_when_reweighting_gains_little():
    tight, loose = huber_problem(3), huber_problem(3)
    first = Solver().gn_step(huber_problem(3))
    mismatch = first.reweighting_gain / first.cost_before
    # Below the re-weighting bound the first step cannot stop the solve; above it (and the model's mismatch) it does.
    stopped_late = Solver().solve(tight, model_tolerance=0.5 * mismatch, relative_cost_tolerance=0.0)
    stopped_early = Solver().solve(loose, model_tolerance=2.0 * mismatch, relative_cost_tolerance=0.0)
    assert stopped_late.iterations > 1
    assert stopped_early.iterations == 1 and stopped_early.reason == "model"
