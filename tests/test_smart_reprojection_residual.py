"""The smart reprojection residual (landmark eliminated inside the block, Forster et al. 2017; P2 "RI-FLS smart"):
its squared norm is the profile cost min_l ||r(x, l)||^2 and its Jacobian gives that cost's exact gradient (central
differences, every chart, mono/stereo/mixed views); at zero residual the Jacobian is the central-difference one;
its normal equations are the Schur complement of the point (P1 Thm 5.5); degenerate geometry makes it inactive."""

import numpy as np
import pytest

from numdiff import central_jacobian
from slamlens.manifold import NavStateChart
from slamlens.cost import nav_state_storage, split_nav_state
from slamlens.models import ReprojectionResidual, SmartReprojectionResidual, make_gate
from smart_scene import EVALUATION_GATE, motion, point_ahead, smart_block, stereo_rig

CHARTS = ["traditional_global", "traditional_local", "right_invariant"]
STEREO_PATTERNS = {"mono": [False] * 4, "stereo": [True] * 4, "mixed": [True, False, False, True]}


@pytest.fixture(scope="module")
def rig():
    return stereo_rig()


def true_states():
    m = motion()
    return [m.nav_state(0.2 * k) for k in range(4)]


def perturbed(states, rng, scale=1e-2):
    chart = NavStateChart("traditional_global")
    return [nav_state_storage(*chart.plus(*split_nav_state(x), rng.normal(0.0, scale, 9))) for x in states]


def plus(chart, x, d):
    return nav_state_storage(*NavStateChart(chart).plus(*split_nav_state(x), d))


def stacked_world_point(views, states, p_W, chart):
    """Full residual, H_x (block-diagonal over the states) and H_l of the world-point reprojection residuals."""
    rows, Hx, Hl = [], [], []
    for k, (x, (cams, T_BC, uv)) in enumerate(zip(states, views)):
        rep = ReprojectionResidual("world_point", "nav_state", cams, T_BC, uv, 1.0)
        r, (Jx, Jl) = rep.evaluate([x, p_W], [chart, "traditional_global"])
        rows.append(r)
        row_x = np.zeros((r.size, 9 * len(states)))
        row_x[:, 9 * k:9 * k + 9] = Jx
        Hx.append(row_x)
        Hl.append(Jl)
    return np.concatenate(rows), np.vstack(Hx), np.vstack(Hl)


def noisy_case(rig, pattern, seed):
    rng = np.random.default_rng(seed)
    states = true_states()
    p_W = point_ahead(states[1], rig, [0.4, -0.3, 4.0])
    block, views = smart_block(rig, states, p_W, STEREO_PATTERNS[pattern], noise_px=2.0, rng=rng)
    return block, views, perturbed(states, rng)


@pytest.mark.parametrize("chart", CHARTS)
@pytest.mark.parametrize("pattern", list(STEREO_PATTERNS))
def test_jacobian_gives_the_exact_gradient_of_the_profile_cost(rig, chart, pattern):
    block, _, states = noisy_case(rig, pattern, seed=3)
    assert block.residual_dim == block.stacked_rows - 3
    r, J = block.evaluate(states, [chart] * 4)
    assert r @ r > 1.0  # 2 px noise and 1 cm / 0.6 deg state errors: far from zero

    def cost(d):
        xs = [plus(chart, x, d[9 * k:9 * k + 9]) for k, x in enumerate(states)]
        rr, _ = block.evaluate(xs, [chart] * 4)
        return np.array([rr @ rr])

    numeric = central_jacobian(cost, np.zeros(36), eps=1e-6)[0]
    analytic = 2.0 * np.concatenate([Jk.T @ r for Jk in J])
    # The triangulated point is the minimizer to ~1e-12 m, so the envelope theorem holds to round-off; central
    # differences of a cost ~10 with eps 1e-6 are good to ~1e-7 relative.
    np.testing.assert_allclose(analytic, numeric, atol=1e-6 * max(1.0, np.abs(numeric).max()))


@pytest.mark.parametrize("chart", CHARTS)
@pytest.mark.parametrize("pattern", list(STEREO_PATTERNS))
def test_jacobian_matches_central_differences_at_zero_residual(rig, chart, pattern):
    # Exact pixels at the true states: r = 0, so the change of the null-space basis N with x (multiplied by r)
    # drops out of d(N^T r)/dx, which is then exactly N^T H_x.
    states = true_states()
    p_W = point_ahead(states[1], rig, [0.4, -0.3, 4.0])
    block, _ = smart_block(rig, states, p_W, STEREO_PATTERNS[pattern])
    r, J = block.evaluate(states, [chart] * 4)
    assert np.abs(r).max() < 1e-9
    numeric = block.numerical_jacobians(states, [chart] * 4, 1e-6)
    for Ja, Jn in zip(J, numeric):
        np.testing.assert_allclose(Ja, Jn, atol=1e-6 * max(1.0, np.abs(Jn).max()))


@pytest.mark.parametrize("chart", CHARTS)
@pytest.mark.parametrize("pattern", list(STEREO_PATTERNS))
def test_normal_equations_are_the_schur_complement_of_the_point(rig, chart, pattern):
    """P1 Thm 5.5 for one landmark: with H_x, H_l, r of the world-point residuals at the triangulated point,
    J^T J = H_x^T (I - P) H_x and J^T r_s = H_x^T (I - P) r, P = H_l (H_l^T H_l)^{-1} H_l^T; ||r_s|| = ||r||."""
    block, views, states = noisy_case(rig, pattern, seed=5)
    tri = block.triangulate_point(states)
    assert tri.ok
    r_full, Hx, Hl = stacked_world_point(views, states, tri.point, chart)
    np.testing.assert_allclose(Hl.T @ r_full, 0.0, atol=1e-8)  # the point minimizes the stacked residual
    P = Hl @ np.linalg.solve(Hl.T @ Hl, Hl.T)
    rs, J = block.evaluate(states, [chart] * 4)
    J = np.hstack(J)
    scale = np.abs(Hx.T @ Hx).max()
    np.testing.assert_allclose(J.T @ J, Hx.T @ (np.eye(P.shape[0]) - P) @ Hx, atol=1e-10 * scale)
    np.testing.assert_allclose(J.T @ rs, Hx.T @ (np.eye(P.shape[0]) - P) @ r_full, atol=1e-10 * scale)
    assert rs @ rs == pytest.approx(r_full @ r_full, rel=1e-12)


def test_one_stereo_view_alone_carries_no_pose_information(rig):
    # The point triangulated from one rigid stereo pair moves with the body: the residual left after eliminating
    # it (1 row, the epipolar error) does not depend on the body pose. Hence smart tracks need two states.
    rng = np.random.default_rng(2)
    states = true_states()[:1]
    block, _ = smart_block(rig, states, point_ahead(states[0], rig, [0.2, 0.1, 3.0]), [True], noise_px=1.0, rng=rng)
    assert block.residual_dim == 1
    r, (J,) = block.evaluate(states, ["right_invariant"])
    assert abs(r[0]) > 1e-3
    assert np.abs(J).max() < 1e-9


def test_zero_parallax_and_points_behind_are_inactive_not_errors(rig):
    states = true_states()
    p_W = point_ahead(states[0], rig, [0.2, 0.1, 3.0])
    # The same position twice (a rotation-only pair): the rays meet anywhere along the line, parallax zero.
    R1, v1, p1 = split_nav_state(states[1])
    same_place = [states[0], nav_state_storage(R1, v1, split_nav_state(states[0])[2])]
    block, _ = smart_block(rig, same_place, p_W, [False, False], gate=dict(min_parallax_deg=1.0))
    assert not block.is_valid(same_place, ["right_invariant"] * 2)
    with pytest.raises(ValueError, match="not defined"):
        block.evaluate(same_place, ["right_invariant"] * 2)
    # Evaluated with both bodies moved 6 m forward along the left optical axis: the point is 3 m behind.
    block, _ = smart_block(rig, states[:2], p_W, [False, False])
    assert block.is_valid(states[:2], ["traditional_global"] * 2)
    moved = []
    for x in states[:2]:
        R, v, p = split_nav_state(x)
        moved.append(nav_state_storage(R, v, p + 6.0 * R @ rig.T_BC_left[:3, 2]))
    assert not block.is_valid(moved, ["traditional_global"] * 2)


def test_bad_construction_is_a_clear_error(rig):
    states = true_states()
    p_W = point_ahead(states[0], rig, [0.2, 0.1, 3.0])
    with pytest.raises(ValueError, match="at least 4 rows"):
        smart_block(rig, states[:1], p_W, [False])


def test_repeated_evaluations_are_those_of_a_fresh_block(rig):
    # evaluate() reuses its last result when called again at the same values and charts: the reuse must never
    # return a stale result for other values or another chart.
    block, views, states = noisy_case(rig, "mixed", seed=7)
    other = perturbed(states, np.random.default_rng(8))
    sequence = [(states, "right_invariant"), (states, "right_invariant"), (other, "right_invariant"),
                (states, "traditional_global"), (states, "right_invariant")]  # fmt: skip
    for values, chart in sequence:
        r, J = block.evaluate(values, [chart] * 4)
        fresh = SmartReprojectionResidual("nav_state", views, 1.0, make_gate(**EVALUATION_GATE))
        r_fresh, J_fresh = fresh.evaluate(values, [chart] * 4)
        np.testing.assert_array_equal(r, r_fresh)
        for a, b in zip(J, J_fresh):
            np.testing.assert_array_equal(a, b)
