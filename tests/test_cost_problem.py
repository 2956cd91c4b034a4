"""Problem bookkeeping (add/remove, kind checks), robust losses by reweighting, and first-estimate Jacobians."""

import numpy as np
import pytest

from slamlens import lie
from slamlens.cost import Problem, pose_storage
from slamlens.solve import Solver, linearize


def test_removing_a_variable_requires_its_residuals_gone_and_ids_are_checked():
    p = Problem()
    p.add_variable(0, "point2", [0, 0])
    p.add_variable(1, "pose2", [0, 0, 0])
    rid = p.add_residual("planar_point_world", [1, 0], z=[1, 1], sqrt_information=np.eye(2))
    with pytest.raises(RuntimeError, match="residuals still touch it"):
        p.remove_variable(0)
    with pytest.raises(ValueError, match="expects a pose2 at position 0"):
        p.add_residual("planar_point_world", [0, 1], z=[1, 1], sqrt_information=np.eye(2))
    with pytest.raises(ValueError, match="already exists"):
        p.add_variable(0, "point2", [0, 0])
    with pytest.raises(ValueError, match="missing parameter 'z'"):
        p.add_residual("planar_point_world", [1, 0], sqrt_information=np.eye(2))
    with pytest.raises(ValueError, match="unknown residual 'nope'"):
        p.add_residual("nope", [1, 0])
    with pytest.raises(ValueError, match="has 3 numbers, expected 2"):
        p.set_value(0, [1, 2, 3])
    p.remove_residual(rid)
    p.remove_variable(0)
    assert p.variable_ids() == [1] and p.num_residuals == 0


def huber(s, d):
    return s if s <= d * d else 2 * d * np.sqrt(s) - d * d


def cauchy(s, d):
    return d * d * np.log1p(s / (d * d))


@pytest.mark.parametrize("loss,rho,weight", [
    ("huber", huber, lambda s, d: 1.0 if s <= d * d else d / np.sqrt(s)),
    ("cauchy", cauchy, lambda s, d: 1.0 / (1.0 + s / (d * d))),
])
def test_robust_loss_cost_is_rho_and_step_is_the_reweighted_least_squares_step(loss, rho, weight):
    # Two linear residuals on one point2: a prior and an outlying observation under a robust loss.
    p = Problem()
    p.add_variable(0, "point2", [0.0, 0.0])
    p.add_prior(0, [0.0, 0.0], np.eye(2))
    A, r0, d = np.array([[2.0, 0.5], [0.0, 1.5]]), np.array([4.0, -3.0]), 1.0
    # The observation A x + r0 written as a prior S (x - mean): S = A, mean = -A^{-1} r0.
    mean = -np.linalg.solve(A, r0)
    p.add_prior(0, mean, A, loss=loss, loss_scale=d)
    s = float(r0 @ r0)
    assert p.cost() == pytest.approx(0.0 + rho(s, d), rel=1e-14)
    w = weight(s, d)
    J = np.vstack([np.eye(2), np.sqrt(w) * A])
    C = np.concatenate([np.zeros(2), np.sqrt(w) * r0])
    expected = -np.linalg.solve(J.T @ J, J.T @ C)
    Solver().gn_step(p)
    np.testing.assert_allclose(p.value(0), expected, atol=1e-12)


def residual_rows(p, rid):
    """Rows of residual `rid` in slamlens.solve.linearize's stacked J (residuals in id order)."""
    start = 0
    for r in p.residual_ids():
        dim = p.evaluate(r)[0].size
        if r == rid:
            return slice(start, start + dim)
        start += dim
    raise KeyError(rid)


def columns(ids, offsets, vid, dim):
    o = offsets[ids.index(vid)]
    return slice(o, o + dim)


def two_poses_and_a_point(first_estimate_jacobians, fixed_prior_jacobian=False):
    p = Problem()
    R0 = np.asarray(lie.so3_exp([0.3, -0.2, 0.5]))
    p.add_variable(0, "pose", pose_storage(R0, [0.1, 0.2, 0.3]), chart="traditional_local")
    p.add_variable(1, "pose", pose_storage(R0, [1.0, 0.0, 0.0]), chart="traditional_local")
    p.add_variable(2, "point3", [3.0, 1.0, 2.0])
    p.add_prior(0, p.value(0), np.eye(6) * 10)
    p.add_residual("relative_position", [0, 2], z=[2.0, 1.0, 1.5], sqrt_information=np.eye(3))
    p.add_residual("relative_position", [1, 2], z=[2.0, 1.0, 2.0], sqrt_information=np.eye(3))
    m = Solver().marginalize(p, [2], first_estimate_jacobians=first_estimate_jacobians,
                             fixed_prior_jacobian=fixed_prior_jacobian)
    assert m.blanket == [0, 1]
    x_star = {0: p.value(0).copy(), 1: p.value(1).copy()}
    # Move both poses well away from the linearization point.
    for vid, w in ((0, [0.4, 0.1, -0.3]), (1, [-0.2, 0.3, 0.1])):
        moved = p.value(vid).copy()
        moved[:9] = (np.asarray(lie.so3_exp(w)) @ moved[:9].reshape(3, 3, order="F")).ravel(order="F")
        p.set_value(vid, moved)
    return p, m, x_star


def linearize_with_the_prior_jacobian_R(p, m):
    """The dense linearization, after checking that the prior's rows are R for both poses although they moved."""
    ids, offsets, J, C = linearize(p)
    R = p.linear_prior(m.prior)["R"]
    rows = residual_rows(p, m.prior)
    np.testing.assert_allclose(J[rows, columns(ids, offsets, 0, 6)], R[:, :6], atol=1e-15)
    np.testing.assert_allclose(J[rows, columns(ids, offsets, 1, 6)], R[:, 6:], atol=1e-15)
    return ids, offsets, J, C


def test_first_estimate_jacobians_keep_a_linear_priors_jacobian_fixed():
    p, m, _ = two_poses_and_a_point(first_estimate_jacobians=True)
    linearize_with_the_prior_jacobian_R(p, m)
    # Without FEJ the prior's Jacobian is R D(x, x*), which moved with the poses.
    p2, m2, _ = two_poses_and_a_point(first_estimate_jacobians=False)
    ids2, offsets2, J2, _ = linearize(p2)
    R2 = p2.linear_prior(m2.prior)["R"]
    assert np.abs(J2[residual_rows(p2, m2.prior), columns(ids2, offsets2, 0, 6)] - R2[:, :6]).max() > 1e-2


def test_a_fixed_prior_jacobian_is_R_away_from_the_linearization_point():
    """P2 eq. 18's linear factor: the prior's Jacobian stays R while its value is still R (x [-] x*) + r0, in the
    dense linearization and in the solver's normal equations (which form D^T Lambda D without a Jacobian); the
    other residuals are still linearized at the current values."""
    p, m, _ = two_poses_and_a_point(first_estimate_jacobians=False, fixed_prior_jacobian=True)
    ids, _, J, C = linearize_with_the_prior_jacobian_R(p, m)
    exact, _, _ = two_poses_and_a_point(first_estimate_jacobians=False)
    np.testing.assert_allclose(C, linearize(exact)[3], atol=1e-12)  # the same value as the exact prior's
    assert np.abs(J - linearize(exact)[2]).max() > 1e-2  # but not the same Jacobian
    info_ids, _, H = Solver().information(p)
    assert info_ids == ids
    np.testing.assert_allclose(H, J.T @ J, atol=1e-9 * np.abs(H).max())
    assert p.first_estimate(0) is None and p.first_estimate(1) is None  # not FEJ: the others' Jacobians move


def test_first_estimate_jacobians_apply_to_every_residual_of_the_blanket():
    p, _, x_star = two_poses_and_a_point(first_estimate_jacobians=True)
    np.testing.assert_array_equal(p.first_estimate(0), x_star[0])
    prior0 = [r for r in p.residual_ids() if p.residual_variables(r) == [0]][0]
    ids, offsets, J, C = linearize(p)
    moved = p.value(0).copy()
    r_moved, J_moved = p.evaluate(prior0)
    p.set_value(0, x_star[0])
    _, J_first = p.evaluate(prior0)
    p.set_value(0, moved)
    rows = residual_rows(p, prior0)
    np.testing.assert_allclose(J[rows, columns(ids, offsets, 0, 6)], J_first[0], atol=1e-15)
    np.testing.assert_allclose(C[rows], r_moved, atol=1e-15)  # the residual itself is at the current value
    assert np.abs(J_moved[0] - J_first[0]).max() > 1e-2
