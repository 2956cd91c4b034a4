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
    seen = {100 + j: range(j, min(j + 3, N_POSES)) for j in range(N_POSES)}
    seen.update({1000 + j: range(N_POSES) for j in range(3)})
    return chain_with_landmarks(seed, N_POSES, seen)


def chain_with_landmarks(seed, n_poses, seen):
    """``n_poses`` random poses with priors and a point landmark per entry of ``seen`` (id -> observing poses)."""
    rng = np.random.default_rng(seed)
    p = Problem()
    add_random_poses_with_priors(p, rng, n_poses)
    for lid, poses in seen.items():
        f = rng.normal(size=3) * 3
        p.add_variable(lid, "point3", f)
        for i in poses:
            p.add_residual("relative_position", [i, lid], z=rng.normal(size=3) + f, sqrt_information=2 * np.eye(3))
    return p


def dense_solution(p):
    """P1 Thm 4.1 without any elimination: the linearization, its Gauss-Newton step and inv(J^T J)."""
    ids, offsets, J, C = linearize(p)
    H = J.T @ J
    return ids, offsets, J, C, -np.linalg.solve(H, J.T @ C), np.linalg.inv(H)


def test_arrowhead_ordering_gives_the_gauss_newton_step_and_covariance_of_p1():
    for seed in range(2):
        p = room_chain(seed)
        ids, offsets, J, C, delta, Sigma = dense_solution(p)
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


def torus_like_chain(seed, n_poses=60):
    """P2's torus in miniature: 60 poses with priors; every pose starts a short track seen by it and the next
    two (span 18 unknowns, eliminated), and every 6th pose a long track seen by the next 12 poses (72 unknowns,
    wider than a 48-column panel), which ends mid-batch: no revisit, no track reaching the last pose."""
    seen = {100 + j: range(j, min(j + 3, n_poses)) for j in range(n_poses)}
    seen.update({1000 + j: range(j, j + 12) for j in range(0, n_poses - 18, 6)})
    return chain_with_landmarks(seed, n_poses, seen)


def test_long_tracks_kept_after_their_last_observer_give_the_step_and_covariance_of_p1():
    # The banded path of a long batch (solve/ordering.cpp keep_in_reduced, the envelope factorization's own
    # panels for tall columns, the newest state's covariance by forward substitution from its first row) must
    # be P1 Thm 4.1's step and covariance, as the dense solve of J^T J without any elimination gives them.
    for seed in range(2):
        p = torus_like_chain(seed)
        ids, offsets, J, C, delta, Sigma = dense_solution(p)
        last = 59
        for asked in ([last], [23, last], [0, 31]):
            cols = np.concatenate([block_columns(ids, offsets, p, v) for v in asked])
            np.testing.assert_allclose(Solver(schur_landmarks=True, dense_limit=0).covariance(p, asked),
                                       Sigma[np.ix_(cols, cols)], atol=1e-9, rtol=0)  # fmt: skip
        reference = torus_like_chain(seed)
        Solver(schur_landmarks=False).gn_step(reference)
        solver = Solver(schur_landmarks=True, dense_limit=0)
        result = solver.gn_step(p)
        # Each long track kept right after its last observer (pose j + 11), the short ones eliminated.
        long_tracks = [1000 + j for j in range(0, 42, 6)]
        assert [v for v in result.ids if v < 100] == list(range(60))
        assert [v for v in result.ids if v >= 100] == long_tracks
        for lid in long_tracks:
            assert result.ids.index(lid) == result.ids.index(lid - 1000 + 11) + 1
        for vid in ids:
            np.testing.assert_allclose(p.value(vid), reference.value(vid), atol=1e-9, rtol=0)
        assert result.predicted_decrease == pytest.approx(-(J.T @ C) @ delta, rel=1e-9)
        # The newest pose's covariance from this step's factorization (the engine's per-frame report).
        cols = block_columns(ids, offsets, reference, last)
        np.testing.assert_allclose(solver.step_covariance(p, [last]), Sigma[np.ix_(cols, cols)], atol=1e-9, rtol=0)
