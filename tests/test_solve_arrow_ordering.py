"""Above dense_limit, landmarks whose observations span the whole problem stay in the reduced system, ordered last
(solve/ordering.hpp long_span_landmarks: an arrowhead matrix instead of the dense Schur system a revisited room
gives). The step and the covariance must be those of P1 Thm 4.1 as without it, to 1e-9."""

import numpy as np
import pytest

from random_problems import add_random_poses_with_priors, block_columns
from slamlens.cost import Problem
from slamlens.solve import Solver, linearize

N_POSES = 40


def room_chain(seed):
    """40 poses with priors; a local landmark per pose seen by it and the next two (span 3 poses = 18 unknowns)
    and 3 room landmarks seen by every pose (span 240 unknowns). long_span_landmarks' model, n = 240: eliminating
    all costs n 240^2 = 1.4e7, keeping the 3 room landmarks n 18^2 + 9 (n + 9)^2 = 6.4e5: they are kept."""
    rng = np.random.default_rng(seed)
    p = Problem()
    add_random_poses_with_priors(p, rng, N_POSES)
    seen = {100 + j: range(j, min(j + 3, N_POSES)) for j in range(N_POSES)}
    seen.update({1000 + j: range(N_POSES) for j in range(3)})
    for lid, poses in seen.items():
        f = rng.normal(size=3) * 3
        p.add_variable(lid, "point3", f)
        for i in poses:
            p.add_residual("relative_position", [i, lid], z=rng.normal(size=3) + f, sqrt_information=2 * np.eye(3))
    return p


def test_arrowhead_ordering_gives_the_gauss_newton_step_and_covariance_of_p1():
    for seed in range(2):
        p = room_chain(seed)
        ids, offsets, J, C = linearize(p)
        H = J.T @ J
        delta = -np.linalg.solve(H, J.T @ C)
        Sigma = np.linalg.inv(H)
        poses = [0, 17, N_POSES - 1]
        cols = np.concatenate([block_columns(ids, offsets, p, v) for v in poses])
        solver = Solver(schur_landmarks=True, dense_limit=0)
        np.testing.assert_allclose(solver.covariance(p, poses), Sigma[np.ix_(cols, cols)], atol=1e-9, rtol=0)
        reference = room_chain(seed)
        Solver(schur_landmarks=False).gn_step(reference)
        result = solver.gn_step(p)
        # The room landmarks kept, last (among themselves by first observation: here all tie).
        assert result.ids[:N_POSES] == list(range(N_POSES)) and sorted(result.ids[N_POSES:]) == [1000, 1001, 1002]
        for vid in ids:
            np.testing.assert_allclose(p.value(vid), reference.value(vid), atol=1e-9, rtol=0)
        assert result.predicted_decrease == pytest.approx(-(J.T @ C) @ delta, rel=1e-9)
