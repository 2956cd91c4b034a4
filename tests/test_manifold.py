"""Charts: (x [+] d) [-] x = d and x [+] (a [-] x) = a for every chart and variable kind; the
right-invariant chart is X = exp(xi) X_bar (P2 eq. 21) and invariant under right multiplication."""

import numpy as np
import pytest

from slamlens import lie, manifold


def random_nav(rng):
    return lie.so3_exp(rng.normal(size=3)), rng.normal(size=3), rng.normal(size=3)


@pytest.mark.parametrize("kind", manifold.CHART_KINDS)
def test_nav_state_chart_inverse_properties(kind, rng):
    chart = manifold.NavStateChart(kind)
    assert chart.kind == kind and chart.dim == 9
    for _ in range(50):
        x = random_nav(rng)
        d = rng.normal(size=9) * 0.7
        np.testing.assert_allclose(chart.minus(*chart.plus(*x, d), *x), d, atol=1e-10)
        a = random_nav(rng)
        back = chart.plus(*x, chart.minus(*a, *x))
        for got, want in zip(back, a):
            np.testing.assert_allclose(got, want, atol=1e-10)


@pytest.mark.parametrize("kind", manifold.CHART_KINDS)
def test_pose_chart_inverse_properties(kind, rng):
    chart = manifold.PoseChart(kind)
    for _ in range(50):
        R, p = lie.so3_exp(rng.normal(size=3)), rng.normal(size=3)
        d = rng.normal(size=6) * 0.7
        np.testing.assert_allclose(chart.minus(*chart.plus(R, p, d), R, p), d, atol=1e-10)


def test_traditional_charts_perturb_rotation_globally_or_locally(rng):
    R, v, p = random_nav(rng)
    d = rng.normal(size=9)
    Rg, vg, pg = manifold.NavStateChart("traditional_global").plus(R, v, p, d)
    Rl, _, _ = manifold.NavStateChart("traditional_local").plus(R, v, p, d)
    np.testing.assert_allclose(Rg, lie.so3_exp(d[:3]) @ R, atol=1e-14)  # P2 eq. 35
    np.testing.assert_allclose(Rl, R @ lie.so3_exp(d[:3]), atol=1e-14)  # P1 Sec. III
    np.testing.assert_allclose(vg, v + d[3:6])
    np.testing.assert_allclose(pg, p + d[6:9])


def _se23(R, v, p):
    X = np.eye(5)
    X[:3, :3], X[:3, 3], X[:3, 4] = R, v, p
    return X


def test_right_invariant_chart_is_p2_equation_21_and_right_invariant(rng):
    chart = manifold.NavStateChart("right_invariant")
    x, y = random_nav(rng), random_nav(rng)
    d = rng.normal(size=9)
    np.testing.assert_allclose(_se23(*chart.plus(*x, d)), lie.se23_exp(d) @ _se23(*x), atol=1e-12)
    # The error between a and b equals the error between aY and bY for any Y.
    a = chart.plus(*x, rng.normal(size=9) * 0.3)
    Y = _se23(*y)
    aY, xY = _se23(*a) @ Y, _se23(*x) @ Y
    err = chart.minus(*a, *x)
    err_Y = chart.minus(aY[:3, :3], aY[:3, 3], aY[:3, 4], xY[:3, :3], xY[:3, 3], xY[:3, 4])
    np.testing.assert_allclose(err, err_Y, atol=1e-10)


def test_vector_and_product_charts(rng):
    chart = manifold.nav_bias_chart("right_invariant")
    assert chart.dim == 15
    x = (*random_nav(rng), rng.normal(size=6))
    d = rng.normal(size=15) * 0.5
    np.testing.assert_allclose(chart.minus(*chart.plus(*x, d), *x), d, atol=1e-10)
    # The nav-state block is the NavState chart's, the biases are additive.
    R, v, p, b = chart.plus(*x, d)
    np.testing.assert_allclose(np.hstack([R.ravel(), v, p]),
                               np.hstack([a.ravel() for a in manifold.NavStateChart("right_invariant").plus(*x[:3], d[:9])]))
    np.testing.assert_allclose(b, x[3] + d[9:], atol=1e-15)
    with pytest.raises(ValueError, match="expected \\(15,\\)"):
        chart.plus(*x, np.zeros(9))


def test_unknown_chart_kind_is_a_clear_error():
    with pytest.raises(ValueError, match="unknown chart kind 'global'"):
        manifold.NavStateChart("global")
