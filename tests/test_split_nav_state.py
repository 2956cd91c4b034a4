"""Marginalizing part of a NavState (cost/split_nav_state_residual.hpp): a NavState re-expressed as Pose +
Velocity leaves every residual, its Jacobians and the Gauss-Newton step unchanged (traditional charts), and
marginalizing the velocity and bias of the split state is the Schur complement of the dense information --
P1's pose-only MSCKF clones (Alg. 2 / 9). A right-invariant NavState splits into a right-invariant SE(3) pose and
an additive velocity: the cost and the Jacobians stay exact, and marginalizing the velocity leaves exactly the
marginal of the NavState's (xi_theta, xi_p): the pose clones of the decoupled right-invariant MSCKF."""

import numpy as np
import pytest

from imu_motion import ConstantRateMotion
from slamlens.cost import Problem, nav_state_storage, split_nav_state
from slamlens.lie import so3_exp
from slamlens.models import Camera, ImuResidual, ReprojectionResidual, preintegrate
from slamlens.solve import Solver, linearize

NAV0, BIAS0, NAV1, BIAS1, POSE0, VEL0 = 0, 1, 2, 3, 10, 11
LANDMARKS = range(100, 106)
NOISE = (1.2e-3, 8e-3, 2e-5, 5.5e-5)  # P2 Table 1 densities
CAMERA = Camera((450.0, 450.0, 376.0, 240.0), "radial-tangential", (0.0, 0.0, 0.0, 0.0), 752, 480)
SPACING = 0.2


def _perturbed_nav(x, rng, scale):
    R, v, p = split_nav_state(x)
    return nav_state_storage(so3_exp(rng.normal(0, scale / 10, 3)) @ R, v + rng.normal(0, scale, 3),
                             p + rng.normal(0, scale, 3))  # fmt: skip


def build(seed, chart, anchored=False):
    """Two NavState + Bias states 0.2 s apart with a dense linear prior on (NavState_0, Bias_0), the IMU residual
    between them and stereo reprojections of six landmarks from both (well conditioned: mono two-view depths
    leave condition numbers ~1e13, where round-off alone moves a step by 1e-8), every estimate slightly off."""
    rng = np.random.default_rng(seed)
    motion = ConstantRateMotion(R0=so3_exp([0.1, -0.05, 0.3]), v0=(0.8, 0.3, 0.1), omega=(0.4, -0.3, 0.6))
    bias = np.array([0.003, -0.002, 0.001, 0.02, -0.01, 0.03])
    p = Problem()
    truth = {NAV0: motion.nav_state(0.0), NAV1: motion.nav_state(SPACING)}
    p.add_variable(NAV0, "nav_state", _perturbed_nav(truth[NAV0], rng, 0.02), chart)
    p.add_variable(BIAS0, "bias", bias + rng.normal(0, 1e-3, 6))
    p.add_variable(NAV1, "nav_state", _perturbed_nav(truth[NAV1], rng, 0.02), chart)
    p.add_variable(BIAS1, "bias", bias + rng.normal(0, 1e-3, 6))
    # A dense prior about a point off the estimate, so that its chart Jacobians are not the identity.
    A = rng.normal(size=(15, 15))
    p.add_linear_prior([NAV0, BIAS0], np.triu(A) + 5 * np.eye(15), rng.normal(size=15),
                       [_perturbed_nav(truth[NAV0], rng, 0.05), bias])  # fmt: skip
    dt, gyro, accel = motion.samples(0.0, SPACING, 0.005, bias[:3], bias[3:])
    pim = preintegrate(dt, gyro, accel, bias[:3], bias[3:], *NOISE)
    ImuResidual(pim, "traditional", "exact", p.value(NAV0)).add_to(p, [NAV0, BIAS0, NAV1, BIAS1])
    T_BC = [np.eye(4), np.eye(4)]
    T_BC[1][0, 3] = 0.11  # EuRoC-like baseline
    for j in LANDMARKS:
        R0, _, p0 = split_nav_state(truth[NAV0])
        p_W = R0 @ np.array([rng.uniform(-1, 1), rng.uniform(-0.7, 0.7), rng.uniform(3, 6)]) + p0
        uv = []
        for nav in (NAV0, NAV1):
            R, _, pos = split_nav_state(truth[nav])
            pix, ok = CAMERA.project(np.array([T[:3, :3].T @ (R.T @ (p_W - pos) - T[:3, 3]) for T in T_BC]))
            assert ok.all()
            uv.append(pix + rng.normal(0, 1.0, (2, 2)))
        if anchored:  # inverse depth in the camera of state 0, seen from state 1
            p.add_variable(j, "inverse_depth", np.array([*(R0.T @ (p_W - p0))[:2] / (R0.T @ (p_W - p0))[2],
                                                          1.0 / (R0.T @ (p_W - p0))[2]]) + rng.normal(0, 1e-3, 3))
            ReprojectionResidual("inverse_depth", "nav_state", [CAMERA] * 2, T_BC, uv[1], 1.0,
                                 T_BC[0]).add_to(p, [NAV1, NAV0, j])  # fmt: skip
            ReprojectionResidual("inverse_depth_anchor_body", "nav_state", [CAMERA] * 2, T_BC, uv[0], 1.0,
                                 T_BC[0]).add_to(p, [j])  # fmt: skip
        else:
            p.add_variable(j, "point3", p_W + rng.normal(0, 0.05, 3))
            for nav, z in zip((NAV0, NAV1), uv):
                ReprojectionResidual("world_point", "nav_state", [CAMERA] * 2, T_BC, z).add_to(p, [nav, j])
    return p


def composed(p):
    """NavState_0's storage from the split problem's Pose and Velocity."""
    pose, v = p.value(POSE0), p.value(VEL0)
    return np.concatenate([pose[:9], v, pose[9:]])


CHARTS = ["traditional_global", "traditional_local"]
ALL_CHARTS = [*CHARTS, "right_invariant"]


@pytest.mark.parametrize("anchored", [False, True])
@pytest.mark.parametrize("chart", ALL_CHARTS)
def test_split_residuals_have_exact_jacobians_and_the_same_cost(chart, anchored):
    p = build(0, chart, anchored)
    cost = p.cost()
    new = p.split_nav_state(NAV0, POSE0, VEL0)
    assert not p.has_variable(NAV0) and p.kind(POSE0) == "pose" and p.kind(VEL0) == "velocity"
    assert len(new) == len(p.residuals_touching([POSE0, VEL0]))
    assert p.cost() == pytest.approx(cost, rel=1e-12)
    for rid in new:
        _, J = p.evaluate(rid)
        J_num = p.numerical_jacobians(rid, 1e-6)
        for Ja, Jn in zip(J, J_num):
            np.testing.assert_allclose(Ja, Jn, atol=1e-5 * max(1.0, np.abs(Jn).max()))


@pytest.mark.parametrize("anchored", [False, True])
@pytest.mark.parametrize("chart", CHARTS)
def test_split_problem_takes_the_same_gauss_newton_step(chart, anchored):
    whole, split = build(1, chart, anchored), build(1, chart, anchored)
    split.split_nav_state(NAV0, POSE0, VEL0)
    Solver().gn_step(whole)
    Solver().gn_step(split)
    np.testing.assert_allclose(composed(split), whole.value(NAV0), atol=1e-9)
    for v in [BIAS0, NAV1, BIAS1, *LANDMARKS]:
        np.testing.assert_allclose(split.value(v), whole.value(v), atol=1e-9, err_msg=f"variable {v}")


def _dense(p):
    """(ids, {id: columns}, H = J^T J, b = J^T C) of the whole problem at its current values."""
    ids, offsets, J, C = linearize(p)
    ends = list(offsets[1:]) + [J.shape[1]]
    return ids, {i: np.arange(o, e) for i, o, e in zip(ids, offsets, ends)}, J.T @ J, J.T @ C


@pytest.mark.parametrize("chart", ALL_CHARTS)
def test_marginalizing_velocity_and_bias_of_a_split_state_is_the_schur_complement(chart):
    p = build(2, chart)
    p.split_nav_state(NAV0, POSE0, VEL0)
    ids, cols, H, b = _dense(p)
    result = Solver().marginalize(p, [VEL0, BIAS0])
    assert set(result.blanket) == {POSE0, NAV1, BIAS1}
    assert not p.has_variable(VEL0) and not p.has_variable(BIAS0) and p.kind(POSE0) == "pose"
    # The prior plus the untouched residuals carry the Schur complement of the dense information (P1 eq. 9).
    kept, kept_cols, H_after, b_after = _dense(p)
    M = np.concatenate([cols[VEL0], cols[BIAS0]])
    K = np.concatenate([cols[i] for i in kept])
    X = np.linalg.solve(H[np.ix_(M, M)], np.column_stack([H[np.ix_(M, K)], b[M]]))
    H_schur = H[np.ix_(K, K)] - H[np.ix_(K, M)] @ X[:, :-1]
    b_schur = b[K] - H[np.ix_(K, M)] @ X[:, -1]
    np.testing.assert_allclose(H_after, H_schur, atol=1e-9 * np.abs(H_schur).max())
    np.testing.assert_allclose(b_after, b_schur, atol=1e-9 * max(1.0, np.abs(b_schur).max()))


@pytest.mark.parametrize("chart", ALL_CHARTS)
def test_a_pose_clone_holds_the_marginal_of_the_nav_states_rotation_and_position(chart):
    """Marginalizing (Velocity_0, Bias_0) of the split problem leaves the same information on (Pose_0, NavState_1,
    Bias_1) as marginalizing NavState_0's velocity columns and Bias_0 out of the unsplit problem's dense
    information (its (dtheta, dp) columns standing for the pose's): the pose clone loses nothing and gains
    nothing, in the right-invariant chart too (where the split velocity is another coordinate than xi_v)."""
    whole, split = build(4, chart), build(4, chart)
    ids, cols, H, _ = _dense(whole)
    drop = np.concatenate([cols[NAV0][3:6], cols[BIAS0]])
    keep = np.concatenate([cols[NAV0][[0, 1, 2, 6, 7, 8]], cols[NAV1], cols[BIAS1]])
    H_expected = H[np.ix_(keep, keep)] - H[np.ix_(keep, drop)] @ np.linalg.solve(H[np.ix_(drop, drop)],
                                                                                   H[np.ix_(drop, keep)])
    split.split_nav_state(NAV0, POSE0, VEL0)
    Solver().marginalize(split, [VEL0, BIAS0])
    kept, kept_cols, H_after, _ = _dense(split)
    order = np.concatenate([kept_cols[i] for i in (POSE0, NAV1, BIAS1)])
    np.testing.assert_allclose(H_after[np.ix_(order, order)], H_expected, atol=1e-8 * np.abs(H_expected).max())
