"""Cross-check of our Lie groups against GTSAM (Rot3, Pose3, NavState), minding its conventions."""

import numpy as np
import pytest

from slamlens import lie, manifold

gtsam = pytest.importorskip("gtsam")


def test_so3_exp_log_match_gtsam_rot3(rng):
    for _ in range(50):
        w = rng.normal(size=3)
        np.testing.assert_allclose(lie.so3_exp(w), gtsam.Rot3.Expmap(w).matrix(), atol=1e-12)
        R = lie.so3_exp(w)
        np.testing.assert_allclose(lie.so3_log(R), gtsam.Rot3.Logmap(gtsam.Rot3(R)), atol=1e-9)


def test_so3_right_jacobian_matches_gtsam_expmap_derivative(rng):
    for _ in range(20):
        w = rng.normal(size=3)
        np.testing.assert_allclose(lie.so3_right_jacobian(w), gtsam.Rot3.ExpmapDerivative(w), atol=1e-10)
        np.testing.assert_allclose(lie.so3_right_jacobian_inv(w), gtsam.Rot3.LogmapDerivative(w), atol=1e-9)


def test_se3_exp_log_match_gtsam_pose3(rng):
    # gtsam.Pose3.Expmap takes (omega, v), rotation first, as we do.
    for _ in range(50):
        xi = rng.normal(size=6)
        np.testing.assert_allclose(lie.se3_exp(xi), gtsam.Pose3.Expmap(xi).matrix(), atol=1e-12)
        np.testing.assert_allclose(lie.se3_log(lie.se3_exp(xi)), gtsam.Pose3.Logmap(gtsam.Pose3.Expmap(xi)),
                                   atol=1e-9)  # fmt: skip
        np.testing.assert_allclose(lie.se3_right_jacobian(xi), gtsam.Pose3.ExpmapDerivative(xi), atol=1e-9)
        T = gtsam.Pose3.Expmap(xi)
        np.testing.assert_allclose(lie.se3_adjoint(T.matrix()), T.AdjointMap(), atol=1e-12)


def test_se23_exp_matches_gtsam_navstate_expmap(rng):
    # gtsam.NavState.Expmap(xi) with xi = (omega, rho_p, rho_v) in its own order is the SE_2(3) exponential:
    # R = Exp(omega), p = J_l rho_p, v = J_l rho_v. Ours orders the tangent (dtheta, dv, dp).
    for _ in range(50):
        xi = rng.normal(size=9)
        nav = gtsam.NavState.Expmap(np.concatenate([xi[:3], xi[6:9], xi[3:6]]))
        X = lie.se23_exp(xi)
        np.testing.assert_allclose(X[:3, :3], nav.attitude().matrix(), atol=1e-12)
        np.testing.assert_allclose(X[:3, 3], nav.velocity(), atol=1e-12)
        np.testing.assert_allclose(X[:3, 4], nav.position(), atol=1e-12)
        back = gtsam.NavState.Logmap(nav)
        np.testing.assert_allclose(lie.se23_log(X), np.concatenate([back[:3], back[6:9], back[3:6]]), atol=1e-9)


def test_right_invariant_chart_matches_left_composition_with_gtsam_navstate(rng):
    chart = manifold.NavStateChart("right_invariant")
    for _ in range(20):
        R, v, p = lie.so3_exp(rng.normal(size=3)), rng.normal(size=3), rng.normal(size=3)
        d = rng.normal(size=9) * 0.5
        Rn, vn, pn = chart.plus(R, v, p, d)
        left = gtsam.NavState.Expmap(np.concatenate([d[:3], d[6:9], d[3:6]]))
        base = gtsam.NavState(gtsam.Rot3(R), p, v)
        # NavState composition is the SE_2(3) product: (R1 R2, R1 p2 + p1, R1 v2 + v1).
        R1, p1, v1 = left.attitude().matrix(), left.position(), left.velocity()
        np.testing.assert_allclose(Rn, R1 @ R, atol=1e-12)
        np.testing.assert_allclose(vn, R1 @ v + v1, atol=1e-12)
        np.testing.assert_allclose(pn, R1 @ p + p1, atol=1e-12)
        np.testing.assert_allclose(base.attitude().matrix(), R)
