"""A prior whose square root is deferred (MarginalizationOptions::defer_square_root, cost/linear_prior.hpp) is the
same prior: Gauss-Newton steps taken without costs from its information H' and gradient b' equal the eager prior's
to round-off, and when its value is asked for, R and r0 are exactly the eager ones. The one-step filters (ekf,
swf, msckf) use it; the preset tests and P1's equivalence theorems run them that way."""

import numpy as np
import pytest

from random_problems import nonlinear_problem
from slamlens.cost import Problem
from slamlens.solve import Solver


def priors(p):
    out = {}
    for rid in p.residual_ids():
        try:
            out[rid] = p.linear_prior(rid)
        except ValueError:
            pass
    return out


def marginalize_and_step(seed, fej, defer):
    """Marginalize pose 0 and landmark 100, step, then pose 1 (its blanket holds the first prior's variables,
    moved off their first estimates by the step when fej), step again."""
    p, solver = nonlinear_problem(seed), Solver()
    first = solver.marginalize(p, [0, 100], first_estimate_jacobians=fej, defer_square_root=defer)
    solver.gn_step(p, evaluate_cost=not defer)
    second = solver.marginalize(p, [1], first_estimate_jacobians=fej, defer_square_root=defer)
    step = solver.gn_step(p, evaluate_cost=not defer)
    return p, first, second, step


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("fej", [False, True])
def test_a_deferred_prior_gives_the_eager_steps_and_square_root(seed, fej):
    eager, e1, e2, e_step = marginalize_and_step(seed, fej, defer=False)
    deferred, d1, d2, d_step = marginalize_and_step(seed, fej, defer=True)
    assert d1.rank == d2.rank == -1 and d2.sqrt_information.size == 0 and e2.rank > 0
    assert np.isnan(d_step.cost_before) and np.isnan(d_step.cost_after)
    # The first marginalization runs on identical problems: the same H' and b', bit for bit. The steps then differ
    # only in how J^T r is summed (H' delta + b' instead of R^T (R delta + r0)): round-off, which the second
    # marginalization inherits (measured below 1e-13 relative here).
    np.testing.assert_array_equal(d1.information, e1.information)
    np.testing.assert_array_equal(d1.gradient, e1.gradient)
    scale = np.abs(e2.information).max()
    np.testing.assert_allclose(d2.information, e2.information, rtol=0, atol=1e-11 * scale)
    np.testing.assert_allclose(d2.gradient, e2.gradient, rtol=0, atol=1e-11 * max(1.0, np.abs(e2.gradient).max()))
    assert deferred.variable_ids() == eager.variable_ids()
    for vid in eager.variable_ids():
        np.testing.assert_allclose(deferred.value(vid), eager.value(vid), rtol=0, atol=1e-11)
    # Nothing asked for a value yet; linear_prior() does, and the square roots (r0 moved to the first estimates
    # with fej) are the eager ones to that round-off, as is then the cost.
    d_priors, e_priors = priors(deferred), priors(eager)
    assert sorted(d_priors) == sorted(e_priors)
    assert any(d["deferred"] for d in d_priors.values()) and not any(e["deferred"] for e in e_priors.values())
    for rid, d in d_priors.items():
        R = e_priors[rid]["R"]
        np.testing.assert_allclose(d["R"], R, rtol=0, atol=1e-10 * max(1.0, np.abs(R).max()))
        np.testing.assert_allclose(d["r0"], e_priors[rid]["r0"], rtol=0, atol=1e-10 * max(1.0, np.abs(R).max()))
    assert deferred.cost() == pytest.approx(eager.cost(), rel=1e-12)


def test_a_deferred_prior_of_no_information_is_not_added():
    # A variable whose only residual ties it to nothing else leaves an empty blanket: no prior either way.
    p = Problem()
    p.add_variable(0, "point3", [1.0, 2.0, 3.0])
    p.add_prior(0, [1.0, 2.0, 3.5], np.eye(3))
    result = Solver().marginalize(p, [0], defer_square_root=True)
    assert result.prior == -1 and p.num_residuals == 0


def test_a_deferred_square_root_is_the_eager_one_bit_for_bit():
    # First estimates away from the values (shifted by 1e-2) make r0 move: the deferred prior applies that shift
    # when its square root is computed, variable by variable as the marginalization does for the eager one.
    problems = []
    for defer in (False, True):
        p = nonlinear_problem(5)
        for vid in p.variable_ids():
            if vid not in (0, 100):
                p.set_first_estimate(vid, p.value(vid) + 1e-2 * np.sin(np.arange(len(p.value(vid))) + vid))
        result = Solver().marginalize(p, [0, 100], defer_square_root=defer)
        problems.append((p, result.prior))
    (eager, e_id), (deferred, d_id) = problems
    e, d = eager.linear_prior(e_id), deferred.linear_prior(d_id)
    assert d["deferred"] and not e["deferred"]
    np.testing.assert_array_equal(d["R"], e["R"])
    np.testing.assert_array_equal(d["r0"], e["r0"])
    assert deferred.cost() == eager.cost()
