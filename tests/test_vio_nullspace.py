"""P2's central claim on a short simulated VIO window (P2 Sec. "Consistency Property", Supplementary A, C, D).

Four NavState + Bias states 0.2 s apart on the analytic motion of imu_motion.py, preintegrated IMU residuals
between them and stereo observations of landmarks anchored (inverse depth, P2 eq. 42) in the left camera of
state 1. J is the stacked whitened Jacobian; N the 4 unobservable directions (yaw about gravity, 3 translations):
P2 eq. 36 for the traditional chart (depends on v, p), eq. 51 for the right-invariant one (constant); zero for
biases and anchored landmarks (eq. 31).

1. At the true states J N = 0 in both conventions.
2. Marginalize state 0 (Schur complement of the residuals touching it, linearized at the truth; done here in
   numpy, as P1 Thm 4.2 / P2 eq. 18, independently of the solver layer), let the remaining estimates drift along
   the unobservable directions (plus small errors) and relinearize the other residuals there: the information on
   yaw, N^T H N, becomes non-zero with the traditional error (Supp. C, eq. 48) and stays zero with the
   right-invariant error and P2 eq. 25's identity Jacobians (Supp. D, eq. 55); the translations stay
   unobservable in both. With the exact right-invariant Jacobians it stays zero only while the relinearized
   residuals are zero.
3. First-estimate Jacobians (the prior's variables keep their s1 values for every Jacobian): they cure the
   traditional chart only with an IMU error that is invariant under the unobservable directions at any point
   (Forster's body-frame error, "body"); the world-frame errors are only equivariant, so at the mixed (s1, s2)
   points FEJ evaluates, where the IMU residual is not zero, they leak far more than without FEJ. That is what
   fls with fej=true showed on P2's torus (orientation NEES 71 over 10 runs, 4.5 with imu_error=body).
4. The prior's own Jacobian: P2 eq. 18 keeps it at its s1 value R (what the tests above do); the exact
   derivative R D(x [-] x*) at s2 leaks yaw even in the right-invariant chart.
"""

import numpy as np
import pytest

from slamlens.cost import split_nav_state
from slamlens.manifold import NavStateChart
from slamlens.solve import Solver
from vio_window import SETUPS, Window

def unit_columns(N):
    return N / np.linalg.norm(N, axis=0)


def directional_information(H, N):
    """diag(N^T H N): the information the linearized cost holds on each unobservable coordinate of xi (P2 eq. 28),
    yaw in rad^-2 and translations in m^-2 (N's yaw column is per radian about the unit gravity direction)."""
    return np.einsum("ij,ik,kj->j", N, H, N)


def chart_jacobian(chart, x, x_star, eps=1e-6):
    """D = d(x [+] d [-] x*)/dd at d = 0 for one NavState (central differences), the exact prior's D_k."""
    nav = NavStateChart(chart)
    D = np.zeros((9, 9))
    for c in range(9):
        d = np.zeros(9)
        d[c] = eps
        up = nav.minus(*nav.plus(*split_nav_state(x), d), *split_nav_state(x_star))
        down = nav.minus(*nav.plus(*split_nav_state(x), -d), *split_nav_state(x_star))
        D[:, c] = (up - down) / (2 * eps)
    return D


def marginalize_and_relinearize(name, noise, fej=False, prior_jacobian="fixed", start=(0.0, 0.0, 0.0)):
    """Yaw/translation information after marginalizing state 0 at s1 and relinearizing the rest at s2. The prior
    keeps its s1 Jacobian ("fixed", P2 eq. 18) or takes the exact derivative R D(x [-] x*) at s2 ("exact").
    ``start``: where in the world frame the window begins."""
    win = Window(*SETUPS[name], start=start)
    state0 = {0, 1}  # nav_0, bias_0
    touching = [(b, idx) for b, idx in win.blocks if state0 & set(idx)]
    others = [(b, idx) for b, idx in win.blocks if not state0 & set(idx)]
    # Marginalization at s1 (the truth): Schur complement of the linearized residuals touching state 0.
    J_m = win.jacobian(touching)
    H = J_m.T @ J_m
    m = np.arange(win.offsets()[2])  # columns of nav_0 and bias_0
    k = np.arange(win.offsets()[2], win.offsets()[-1])
    H_prior = H[np.ix_(k, k)] - H[np.ix_(k, m)] @ np.linalg.solve(H[np.ix_(m, m)], H[np.ix_(m, k)])
    N_s1 = win.nullspace()[k]
    before = directional_information(H_prior, N_s1)
    # s2: the remaining estimates move, the other residuals are relinearized there; the prior keeps its s1
    # Jacobian (P2 eq. 18) and meets the nullspace evaluated at the latest estimates (P2 Supp. A).
    s1 = list(win.values)
    win.move_estimates(np.random.default_rng(5), keep=state0, noise=noise)
    if fej:  # the prior's variables are evaluated at s1 by every residual (and so is their N)
        for i in {i for _, idx in touching for i in idx} - state0:
            win.values[i] = s1[i]
    J_o = win.jacobian(others)[:, k]
    if prior_jacobian == "exact":
        D = np.eye(len(k))
        for i, kind in enumerate(win.kinds):
            if kind == "nav" and i not in state0:
                at = slice(win.offsets()[i] - k[0], win.offsets()[i + 1] - k[0])
                D[at, at] = chart_jacobian(win.chart, win.values[i], s1[i])
        H_prior = D.T @ H_prior @ D
    H_total = H_prior + J_o.T @ J_o
    return before, directional_information(H_total, win.nullspace()[k])


@pytest.mark.parametrize("name", list(SETUPS))
def test_unobservable_directions_before_marginalization(name):
    win = Window(*SETUPS[name])
    J = win.jacobian(win.blocks)
    N = unit_columns(win.nullspace())
    # Exact zeros up to round-off: |J| ~ 1e5 (whitened IMU rows), |J N| ~ 1e-9 measured.
    assert np.abs(J @ N).max() < 1e-8 * np.abs(J).max()
    # And N spans the whole nullspace: J has exactly 4 vanishing singular values.
    s = np.linalg.svd(J / np.linalg.norm(J, axis=0), compute_uv=False)
    assert s[-4:].max() < 1e-9 * s[0]
    assert s[-5] > 1e-6 * s[0]


# "Zero" information: H's largest eigenvalue is ~1e10 (whitened IMU rows), so round-off in N^T H N is ~1e10 *
# 1e-16 * |N|^2 * dims ~ 1e-5; measured <= 2e-8. Spurious information is measured at 230 rad^-2 (drift only,
# a spurious yaw std of 0.07 rad after one marginalization) to 1.3e4 rad^-2 (with residuals).
ZERO_INFO = 1e-4
# noise = 0: the estimates drift exactly along the unobservable directions (residuals stay zero);
# noise = 1e-2: they also move off them (IMU residuals of a few sigma).
NOISE_LEVELS = [0.0, 1e-2]


@pytest.mark.parametrize("name,invariant", [("body_exact", True), ("traditional_exact", False),
                                            ("right_invariant_exact", False)])
def test_body_error_keeps_the_nullspace_away_from_the_truth(name, invariant):
    """J N = 0 wherever the body error is evaluated; the world-frame errors' J N grows with their residual."""
    win = Window(*SETUPS[name])
    win.move_estimates(np.random.default_rng(3), keep=set(), noise=1e-2)
    J = win.jacobian(win.blocks)
    gap = np.abs(J @ unit_columns(win.nullspace())).max() / np.abs(J).max()
    assert gap < 1e-12 if invariant else gap > 1e-5  # measured 4e-18 vs 5e-4 (traditional), 1e-3 (ri)


@pytest.mark.parametrize("noise", NOISE_LEVELS)
@pytest.mark.parametrize("name", ["traditional_exact", "traditional_identity", "body_exact"])
def test_traditional_error_gains_spurious_yaw_information(name, noise):
    before, after = marginalize_and_relinearize(name, noise)
    assert np.abs(before).max() < ZERO_INFO  # the prior itself respects N at s1
    assert after[0] > 10.0  # yaw is now "observed"
    assert np.abs(after[1:]).max() < ZERO_INFO  # translations stay unobservable (N_t is constant, eq. 36)


@pytest.mark.parametrize("noise", NOISE_LEVELS)
def test_right_invariant_error_keeps_yaw_unobservable(noise):
    before, after = marginalize_and_relinearize("right_invariant_identity", noise)
    assert np.abs(before).max() < ZERO_INFO
    assert np.abs(after).max() < ZERO_INFO  # yaw and translations: round-off only


def test_right_invariant_exact_jacobians():
    """With the exact A_j, A_{j|i} of eq. 53 the world-frame error is only equivariant, so J N = O(residual):
    no leak while the estimates drift along N, a leak once residuals are non-zero (P2 Fig. 4's 'slight
    inconsistency', the reason RI-FLS uses eq. 25)."""
    _, drift_only = marginalize_and_relinearize("right_invariant_exact", 0.0)
    assert np.abs(drift_only).max() < ZERO_INFO
    _, with_residuals = marginalize_and_relinearize("right_invariant_exact", 1e-2)
    assert with_residuals[0] > 10.0  # measured 1.4e4 rad^-2, and ~60-95 m^-2 on the translations


def test_right_invariant_exact_leak_grows_with_the_distance_from_the_origin():
    """Why RI-FLS exact is so inconsistent on P2's torus (4-6 m from the origin). The world-frame residual
    r = Log(X_j X_{j|i}^-1) has the position part p_j - dR p_{j|i} ~ dp - dtheta x p_{j|i}: the rotation residual
    times the distance from the origin. The exact A_j = J_l^-1(r), A_{j|i} = -J_r^-1(r) differ from +-I by O(r);
    whitened, the IMU term meets the constant N through (I - Ad_Exp(-r)) N, whose yaw column is O(|r|) with the
    position part of r in it, and whose translation columns are O(|dtheta|) (no distance). So the yaw leak grows
    linearly with the distance, the translation leak does not, and the traditional error's leak is the same
    anywhere. Measured sqrt(yaw information) 120 / 252 / 861 rad^-1 at 0 / 20 / 100 m; translations 95 m^-2."""
    def leak(name, distance):
        _, after = marginalize_and_relinearize(name, 1e-2, start=(distance, 0.0, 0.0))
        return np.sqrt(after[0]), np.abs(after[1:]).max()

    ri = [leak("right_invariant_exact", d) for d in (0.0, 20.0, 100.0)]
    yaw = [y for y, _ in ri]
    assert yaw[0] < yaw[1] < yaw[2] and (yaw[2] - yaw[1]) / 80.0 == pytest.approx((yaw[1] - yaw[0]) / 20.0, rel=0.3)
    assert [t for _, t in ri] == pytest.approx([ri[0][1]] * 3, rel=1e-3) and ri[0][1] > 10.0
    traditional = [leak("traditional_exact", d)[0] for d in (0.0, 100.0)]
    assert traditional[1] == pytest.approx(traditional[0], rel=1e-3) and traditional[0] > 10.0


@pytest.mark.parametrize("noise", NOISE_LEVELS)
@pytest.mark.parametrize("name", ["body_exact", "right_invariant_identity"])
def test_first_estimate_jacobians_keep_yaw_unobservable_with_an_invariant_error(name, noise):
    _, after = marginalize_and_relinearize(name, noise, fej=True)
    assert np.abs(after).max() < ZERO_INFO


@pytest.mark.parametrize("noise", NOISE_LEVELS)
@pytest.mark.parametrize("name", ["traditional_exact", "right_invariant_exact"])
def test_first_estimate_jacobians_leak_with_a_world_frame_error(name, noise):
    """At FEJ's mixed points the IMU residual between the prior's state (s1) and the next (s2) is not zero;
    measured 3e7 rad^-2 on yaw, against 230 (drift only) to 1.3e4 without FEJ."""
    _, without = marginalize_and_relinearize(name, noise)
    _, with_fej = marginalize_and_relinearize(name, noise, fej=True)
    assert with_fej[0] > 10.0 * max(without[0], 10.0)


def test_an_exact_prior_jacobian_leaks_yaw_in_the_right_invariant_chart():
    """With the right-invariant chart N is constant and R N = 0, but the prior's exact derivative R D(x [-] x*)
    meets it as R D N != 0 once the estimates moved off the unobservable directions (noise). The fixed Jacobian R
    (P2 eq. 18, prior_jacobian=fixed) or first estimates (D = I at x*) keep the yaw unobservable. Measured 0.11
    rad^-2 after this one marginalization; ri-fls on table2's 10 streams: orientation NEES 6.12 with the exact
    prior Jacobian, 4.29 with the fixed one."""
    _, exact = marginalize_and_relinearize("right_invariant_identity", 1e-2, prior_jacobian="exact")
    assert exact[0] > 100 * ZERO_INFO and np.abs(exact[1:]).max() < ZERO_INFO
    _, fixed = marginalize_and_relinearize("right_invariant_identity", 1e-2, prior_jacobian="fixed")
    _, first_estimates = marginalize_and_relinearize("right_invariant_identity", 1e-2, fej=True,
                                                     prior_jacobian="exact")  # fmt: skip
    assert np.abs(fixed).max() < ZERO_INFO and np.abs(first_estimates).max() < ZERO_INFO


def information_after_the_solvers_marginalization(name, fixed_prior_jacobian):
    """The same experiment through the C++ problem and solver: marginalize state 0 at s1
    (Solver.marginalize), move the estimates to s2, and read N^T H N off the solver's own normal equations
    (Solver.information, which forms the prior's D^T Lambda D itself)."""
    win = Window(*SETUPS[name])
    p = win.problem()
    Solver().marginalize(p, [0, 1], fixed_prior_jacobian=fixed_prior_jacobian)
    win.move_estimates(np.random.default_rng(5), keep={0, 1}, noise=1e-2)
    for i in range(2, len(win.values)):
        p.set_value(i, win.values[i])
    ids, offsets, H = Solver().information(p)
    assert ids == list(range(2, len(win.values)))
    return directional_information(H, win.nullspace()[win.offsets()[2]:])


def test_the_solvers_fixed_prior_jacobian_keeps_yaw_unobservable():
    """The C++ marginalization with prior_jacobian=fixed keeps the right-invariant nullspace, with the exact prior
    Jacobian it does not (numbers as in the numpy experiment above: 0 vs ~0.1 rad^-2)."""
    fixed = information_after_the_solvers_marginalization("right_invariant_identity", True)
    exact = information_after_the_solvers_marginalization("right_invariant_identity", False)
    assert np.abs(fixed).max() < ZERO_INFO
    assert exact[0] > 100 * ZERO_INFO
