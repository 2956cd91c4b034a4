"""Rank deficiency and indefiniteness are reported with the variables to blame, never returned as huge or NaN
steps; regularization happens only when asked for."""

import numpy as np
import pytest

from slamlens.cost import Problem
from slamlens.solve import RankDeficientError, Solver


def pose_seeing_a_point(kind, seen_dims):
    """A well-determined pose2 and a point observed through a rank-`seen_dims` linear residual only."""
    p = Problem()
    p.add_variable(0, "pose2", [0.0, 0.0, 0.0])
    p.add_prior(0, [0.0, 0.0, 0.0], np.eye(3))
    d = 3 if kind == "point3" else 2
    p.add_variable(7, kind, np.ones(d))
    A = np.zeros((seen_dims, 3 + d))
    A[:, :3] = np.eye(3)[:seen_dims]
    A[:, 3:] = np.eye(d)[:seen_dims]
    p.add_linear_prior([0, 7], A, np.ones(seen_dims), [np.zeros(3), np.zeros(d)])
    return p


@pytest.mark.parametrize("kind", ["point2", "point3"])  # point3 goes through the landmark Schur complement
@pytest.mark.parametrize("dense_limit", [1000, 0])
def test_gn_step_on_an_undetermined_variable_raises_naming_it(kind, dense_limit):
    p = pose_seeing_a_point(kind, seen_dims=1)
    before = p.value(7).copy()
    with pytest.raises(RankDeficientError, match=r"variable\(s\) \[7\]") as error:
        Solver(dense_limit=dense_limit).gn_step(p)
    assert error.value.variables == [7] and isinstance(error.value, ValueError)
    np.testing.assert_array_equal(p.value(7), before)


@pytest.mark.parametrize("kind", ["point2", "point3"])
def test_marginalizing_an_undetermined_variable_raises_naming_it_and_leaves_the_problem_unchanged(kind):
    p = pose_seeing_a_point(kind, seen_dims=1)
    with pytest.raises(RankDeficientError, match=r"\[7\]"):
        Solver().marginalize(p, [7])
    assert p.has_variable(7) and p.num_residuals == 2


def test_explicit_regularization_makes_the_marginalization_well_posed():
    p = pose_seeing_a_point("point2", seen_dims=1)
    result = Solver().marginalize(p, [7], regularization=1e-3)
    assert result.blanket == [0] and not p.has_variable(7)


def test_a_rank_deficient_blanket_prior_keeps_only_the_informed_directions():
    # A point2 seen by two pose2 states through relative positions: the prior on the two poses has rank 2.
    p = Problem()
    for i in (0, 1):
        p.add_variable(i, "pose2", [float(i), 0.0, 0.0])
    p.add_variable(5, "point2", [0.5, 1.0])
    for i in (0, 1):
        p.add_residual("planar_point_world", [i, 5], z=[0.5 - i, 1.0], sqrt_information=np.eye(2))
    result = Solver().marginalize(p, [5])
    assert result.rank == 2
    assert result.sqrt_information.shape == (2, 6)
    np.testing.assert_allclose(result.sqrt_information.T @ result.sqrt_information, result.information, atol=1e-12)


def test_gn_step_reports_a_gauge_freedom():
    # Two poses linked only by a relative residual: the absolute position is free.
    p = Problem()
    p.add_variable(0, "pose2", [0.0, 0.0, 0.0])
    p.add_variable(1, "pose2", [1.0, 0.0, 0.0])
    p.add_residual("planar_unicycle", [0, 1], v=1.0, omega=0.0, dt=1.0, sqrt_information=np.eye(3))
    with pytest.raises(RankDeficientError, match=r"\[0, 1\]"):
        Solver().gn_step(p)


def test_a_vanishing_regularization_drops_only_the_uninformed_direction():
    # What the engine does with a landmark undetermined at marginalization (Engine::marginalize_variables): a
    # point3 seen in x and y only, by two pose2 states. Its z carries no information, so the exact marginal is
    # the Schur complement with the pseudo-inverse, H_RR - H_RM H_MM^+ H_MR; a 1e-6 Tikhonov term gives it to
    # O(1e-6) (without it, the marginalization is refused, test above).
    p = Problem()
    for i in (0, 1):
        p.add_variable(i, "pose2", [0.0, 0.0, 0.0])
    p.add_variable(7, "point3", np.zeros(3))
    A = np.zeros((4, 9))
    A[0:2, 0:2] = np.eye(2)
    A[2:4, 3:5] = 2.0 * np.eye(2)
    A[0:2, 6:8] = A[2:4, 6:8] = -np.eye(2)
    p.add_linear_prior([0, 1, 7], A, np.zeros(4), [np.zeros(3), np.zeros(3), np.zeros(3)])
    with pytest.raises(RankDeficientError, match=r"\[7\]"):
        Solver().marginalize(p, [7])
    result = Solver().marginalize(p, [7], regularization=1e-6)
    H = A.T @ A
    exact = H[:6, :6] - H[:6, 6:] @ np.linalg.pinv(H[6:, 6:]) @ H[6:, :6]
    S = np.asarray(result.sqrt_information)
    np.testing.assert_allclose(S.T @ S, exact, atol=1e-5)
    assert np.abs(exact).max() > 0.5  # the relative information between the poses survives
