"""Re-anchoring an inverse-depth landmark that is already in a marginalization prior (setting
``reanchor_in_prior``; cpp/slamlens/estimators/landmark_reanchoring.hpp, cost/linear_prior_substitution.hpp).

The prior's columns are transformed by the change of variables l_old = g(x_a, x_b, l_new) at the prior's
linearization point. At that point the re-anchored problem is the old one in other coordinates: the same cost, the
same Gauss-Newton step on every pose and bias, the same pose covariance (the landmark's information is not lost,
it is re-expressed). Away from it the two differ only at second order in the distance to the linearization point.
The scene: vio_window.py's four NavStates with IMU residuals and ten stereo landmarks anchored in state 1; state 0
is marginalized, so every landmark is in its prior, then the landmarks move to state 2."""

import numpy as np
import pytest

from estimator_streams import run_ate
from numdiff import central_jacobian
from slamlens.cost import Problem, split_nav_state, storage_minus, storage_plus
from slamlens.estimators import reanchor_inverse_depth
from slamlens.estimators.runner import engine_for, run_stream, step_engine
from slamlens.io.stream import Stream
from slamlens.lie import so3_exp
from slamlens.models import ReprojectionResidual, transfer_inverse_depth
from slamlens.solve import Solver
from vio_window import ANCHOR, NUM_STATES, SETUPS, Window

NEW_ANCHOR = 2
NUM_LANDMARKS = 10


def pose_matrix(R, p):
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def perturbed(T, d):
    """exp(dtheta) R, p + dp: the traditional-global chart transfer_inverse_depth differentiates in."""
    return pose_matrix(so3_exp(d[:3]) @ T[:3, :3], T[:3, 3] + d[3:])


def test_transfer_jacobians_match_central_differences(rng):
    T_BC = pose_matrix(so3_exp([-1.2, 0.05, 1.5]), [0.02, -0.06, 0.01])
    source = pose_matrix(so3_exp([0.1, -0.2, 0.3]), [0.5, 0.2, -0.1])
    target = pose_matrix(so3_exp([0.15, -0.1, 0.25]), [0.7, 0.1, 0.0])
    l = np.array([0.1, -0.05, 0.2])
    ok, l_t, d_l, d_s, d_t = transfer_inverse_depth(l, source, target, T_BC)
    assert ok
    # Round trip: back to the source camera gives the landmark again.
    back = transfer_inverse_depth(l_t, target, source, T_BC)
    np.testing.assert_allclose(back[1], l, atol=1e-14)
    # Central differences of a smooth map with O(1) second derivatives: errors ~ eps^2 = 1e-12.
    np.testing.assert_allclose(d_l, central_jacobian(lambda x: transfer_inverse_depth(x, source, target, T_BC)[1], l),
                               atol=1e-8)
    f_s = lambda d: transfer_inverse_depth(l, perturbed(source, d), target, T_BC)[1]  # noqa: E731
    f_t = lambda d: transfer_inverse_depth(l, source, perturbed(target, d), T_BC)[1]  # noqa: E731
    np.testing.assert_allclose(d_s, central_jacobian(f_s, np.zeros(6)), atol=1e-8)
    np.testing.assert_allclose(d_t, central_jacobian(f_t, np.zeros(6)), atol=1e-8)
    # Behind the target camera: refused.
    assert not transfer_inverse_depth(l, source, pose_matrix(target[:3, :3] @ so3_exp([np.pi, 0, 0]), target[:3, 3]),
                                      T_BC)[0]


class Scene:
    """vio_window's values and IMU residuals in a Problem (variable id = Window index), a prior on state 0, and
    stereo reprojections (pixels with 0.5 px noise) of every landmark from every state, anchored in ANCHOR."""

    def __init__(self, setup, seed=4):
        self.w = Window(*SETUPS[setup])
        self.problem = Problem()
        for i, (kind, value) in enumerate(zip(self.w.kinds, self.w.values)):
            name, chart = {"nav": ("nav_state", self.w.chart), "bias": ("bias", "traditional_global"),
                           "landmark": ("inverse_depth", "traditional_global")}[kind]  # fmt: skip
            self.problem.add_variable(i, name, value, chart)
        for block, idx in self.w.blocks:
            if len(idx) == 4:  # the IMU residuals; the reprojections are made here, with noise
                block.add_to(self.problem, idx)
        self.problem.add_prior(0, self.w.values[0], 100.0 * np.eye(9))
        self.problem.add_prior(1, self.w.values[1], 1000.0 * np.eye(6))
        from euroc_head import stereo_rig

        rig = stereo_rig()
        self.cams, self.T_BC = [rig.left, rig.right], [rig.T_BC_left, rig.T_BC_right]
        self.landmarks = [i for i, kind in enumerate(self.w.kinds) if kind == "landmark"]
        assert len(self.landmarks) == NUM_LANDMARKS
        noise = np.random.default_rng(seed)
        self.pixels, self.residuals = {}, {}
        for lm in self.landmarks:
            p_W = self.world_point(lm, ANCHOR)
            for k in range(NUM_STATES):
                uv = []
                for cam, T in zip(self.cams, self.T_BC):
                    T_WC = self.w.body_matrix(k) @ T
                    pix, ok = cam.project((T_WC[:3, :3].T @ (p_W - T_WC[:3, 3]))[None, :])
                    assert ok[0]
                    uv.append(pix[0] + noise.normal(0.0, 0.5, 2))
                self.pixels[lm, k] = np.array(uv)
        self.add_reprojections(ANCHOR)

    def body(self, k):
        R, _, p = split_nav_state(self.problem.value(2 * k))
        return pose_matrix(R, p)

    def world_point(self, lm, anchor):
        l = self.problem.value(lm)
        T_WA = self.body(anchor) @ self.T_BC[0]
        return T_WA[:3, :3] @ (np.array([l[0], l[1], 1.0]) / l[2]) + T_WA[:3, 3]

    def add_reprojections(self, anchor):
        for lm in self.landmarks:
            for k in range(NUM_STATES):
                if (lm, k) in self.residuals:
                    self.problem.remove_residual(self.residuals.pop((lm, k)))
                if not self.problem.has_variable(2 * k):
                    continue
                model, ids = (("inverse_depth_anchor_body", [lm]) if k == anchor else
                              ("inverse_depth", [2 * k, 2 * anchor, lm]))  # fmt: skip
                block = ReprojectionResidual(model, "nav_state", self.cams, self.T_BC, self.pixels[lm, k], 1.0,
                                             self.T_BC[0])
                self.residuals[lm, k] = block.add_to(self.problem, ids)

    def marginalize_state_0(self):
        for lm in self.landmarks:
            self.residuals.pop((lm, 0))
        Solver().marginalize(self.problem, [0, 1])

    def reanchor(self, anchor):
        done = reanchor_inverse_depth(self.problem, [(lm, 2 * ANCHOR, 2 * anchor) for lm in self.landmarks],
                                      self.T_BC[0])
        assert all(done)
        self.add_reprojections(anchor)

    def move(self, rng, eps):
        """Every variable x <- x [+] eps * N(0, 1) (landmarks scaled to their size, 0.1 of eps)."""
        for vid in self.problem.variable_ids():
            kind, value = self.problem.kind(vid), self.problem.value(vid)
            d = eps * rng.normal(size=len(storage_minus(kind, value, value)))
            if kind == "inverse_depth":
                d *= 0.1
            self.problem.set_value(vid, storage_plus(kind, value, d, self.problem.chart(vid)))

    def nav_bias_ids(self):
        return [i for i in range(2, 2 * NUM_STATES)]


def prior_variables(problem, landmarks):
    """The variables of the one linear prior holding every landmark."""
    priors = [r for r in problem.residual_ids() if set(landmarks) <= set(problem.residual_variables(r))]
    assert len(priors) == 1
    return problem.residual_variables(priors[0])


def step_of(problem, ids):
    """Values of `ids` after one Gauss-Newton step from the current values (the problem is left there)."""
    Solver().gn_step(problem)
    return {i: problem.value(i) for i in ids}


@pytest.mark.parametrize("setup", ["traditional_exact", "right_invariant_identity"])
def test_reanchoring_in_a_prior_keeps_cost_step_and_information_at_the_linearization_point(setup):
    old, new = Scene(setup), Scene(setup)
    old.marginalize_state_0()
    new.marginalize_state_0()
    assert 2 * NEW_ANCHOR not in prior_variables(new.problem, new.landmarks)
    new.reanchor(NEW_ANCHOR)
    assert 2 * NEW_ANCHOR in prior_variables(new.problem, new.landmarks)  # the new anchor joined the prior
    # The same world points and the same cost. Measured: world points within 7e-13 m (the window's rotations are
    # orthonormal to ~1e-13, and R^T stands for R^-1), which moves the reprojection cost (~30) by 2e-11 relative;
    # the prior's part is equal to 1e-15.
    for lm in old.landmarks:
        np.testing.assert_allclose(new.world_point(lm, NEW_ANCHOR), old.world_point(lm, ANCHOR), atol=1e-11)
    assert new.problem.cost() == pytest.approx(old.problem.cost(), rel=1e-9)
    # The same information on the states: their covariance (landmarks eliminated) agrees to round-off of the
    # Schur complements (condition ~ 1e8 -> 1e-9 relative).
    ids = old.nav_bias_ids()
    P_old, P_new = Solver().covariance(old.problem, ids), Solver().covariance(new.problem, ids)
    np.testing.assert_allclose(P_new, P_old, rtol=0, atol=1e-9 * np.abs(P_old).max())
    # The same Gauss-Newton step on every state (T is the identity on them); the step is ~ 1e-2, compared in
    # each variable's chart.
    before = {i: old.problem.value(i) for i in ids}
    after_old, after_new = step_of(old.problem, ids), step_of(new.problem, ids)
    for i in ids:
        kind, chart = old.problem.kind(i), old.problem.chart(i)
        d_old = storage_minus(kind, after_old[i], before[i], chart)
        d_new = storage_minus(kind, after_new[i], before[i], chart)
        assert np.abs(d_old).max() > 1e-6  # a real step
        np.testing.assert_allclose(d_new, d_old, rtol=0, atol=1e-9 * max(1.0, np.abs(d_old).max()))


@pytest.mark.parametrize("setup", ["traditional_exact", "right_invariant_identity"])
def test_the_reanchored_prior_differs_only_at_second_order_near_its_linearization_point(setup):
    gaps = []
    for eps in (1e-4, 1e-5):
        old, new = Scene(setup), Scene(setup)
        old.marginalize_state_0()
        new.marginalize_state_0()
        old.move(np.random.default_rng(9), eps)
        new.move(np.random.default_rng(9), eps)
        new.reanchor(NEW_ANCHOR)  # at the moved values; the prior's columns at its linearization point
        gaps.append(abs(new.problem.cost() - old.problem.cost()))
    # Second order: a tenth of the distance, a hundredth of the gap. Measured ratios 111 (1e-4 / 1e-5; gaps 1.3e-5
    # and 1.2e-7, far above the 1e-12 round-off), tending to 100 from above (204 at 1e-3 / 1e-4: fourth-order
    # terms); a first-order mistake (a wrong Jacobian, a column at the wrong point) gives a ratio of about 10.
    assert gaps[1] > 1e-9
    assert 70.0 < gaps[0] / gaps[1] < 150.0, gaps


def landmarks_in_window(stream_dir, overrides):
    stream = Stream.open(stream_dir)
    engine = engine_for(stream, "ri-fls", overrides)
    return np.array([step_engine(engine, stream, frame)[0].landmarks_in_window for frame in stream.frames()])


def test_landmarks_in_a_prior_outlive_their_second_anchor(clean_replay, tmp_path):
    once = landmarks_in_window(clean_replay, ["reanchor_in_prior=false"])
    always = landmarks_in_window(clean_replay, ["reanchor_in_prior=true"])
    # Re-anchored once (out of no prior), a landmark goes with its second anchor; re-anchored in its prior it stays
    # while a window state observes it. Measured: identical until frame 23, where 61 -> 115 landmarks stay, then
    # 17.4 more per frame on average (at least 6).
    first = int(np.argmax(always != once))
    assert first > 0 and np.array_equal(always[:first], once[:first])
    assert always[first] - once[first] > 30, (always[first], once[first])
    assert (always - once)[first:].mean() > 5.0, (always - once)[first:].mean()
    # And the rewritten priors are exact where it matters: noise-free, the truth is recovered (measured 1.9e-4 m,
    # the presets' bound is 1.5e-3 m; a wrong column or linearization point leaves centimetres).
    run_stream(clean_replay, tmp_path / "run", "ri-fls", ["reanchor_in_prior=true"], progress=False)
    ate, _ = run_ate(tmp_path / "run")
    assert ate.translation_rmse_m < 1.5e-3, ate.translation_rmse_m


def test_a_reanchoring_budget_bounds_the_landmarks_that_join_a_prior(clean_replay, tmp_path):
    """``max_reanchored``: at most that many re-anchored landmarks join a prior per marginalization; the others lose
    the leaving state's views instead, so the landmarks in priors (the dense part of the reduced system) stay within
    the budget while every landmark is still re-anchored."""
    stream = Stream.open(clean_replay)

    def in_priors(overrides):
        # Marginalized at once: delayed, the re-anchored landmarks never enter a dense prior at all
        # (test_delayed_marginalization.py), budget or not.
        engine = engine_for(stream, "fls", [*overrides, "delayed_marginalization=false"])
        return np.array([step_engine(engine, stream, frame)[0].landmarks_in_priors for frame in stream.frames()])

    unbounded, bounded = in_priors([]), in_priors(["max_reanchored=5"])
    # A landmark beyond the budget is re-anchored, not lost: identical until the first marginalization, then more
    # landmarks stay (one kept out of a prior is re-anchored again when its new anchor leaves; measured: 109
    # instead of 60 at frame 23, 3.7 more per frame on average).
    kept, every = landmarks_in_window(clean_replay, ["max_reanchored=5"]), landmarks_in_window(clean_replay, [])
    first = int(np.argmax(kept != every))
    assert first > 0 and kept[first] > every[first], (first, kept[first], every[first])
    assert (kept - every).mean() > 1.0, (kept - every).mean()
    # Without a budget the first marginalization re-anchors every landmark the first frame saw.
    assert unbounded.max() > 20, unbounded.max()
    # The budget counts re-anchored landmarks; one the leaving state saw before it was triangulated in a later
    # anchor joins the prior outside it (measured: at most 6 with a budget of 5).
    assert 0 < bounded.max() <= 8, bounded.max()
    # Fewer views kept, the same estimator otherwise: noise-free, the truth is still recovered.
    run_stream(clean_replay, tmp_path / "run", "fls", ["max_reanchored=5"], progress=False)
    ate, _ = run_ate(tmp_path / "run")
    assert ate.translation_rmse_m < 1.5e-3, ate.translation_rmse_m
