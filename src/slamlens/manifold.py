"""Charts (x [+] d, a [-] b) per variable kind (C++ ``cpp/slamlens/manifold``).

``kind`` is ``"traditional_global"`` (R = Exp(dtheta) R_bar, P2 eq. 35), ``"traditional_local"``
(R = R_bar Exp(dtheta), P1 Sec. III) or ``"right_invariant"`` (X = exp(xi) X_bar on SE_2(3), P2 eq. 21).
"""

from slamlens import _core

NavStateChart = _core.manifold.NavStateChart
NavBiasChart = _core.manifold.NavBiasChart
PoseChart = _core.manifold.PoseChart
nav_chart_to_global = _core.manifold.nav_chart_to_global
nav_global_to_chart = _core.manifold.nav_global_to_chart

CHART_KINDS = ("traditional_global", "traditional_local", "right_invariant")


def nav_bias_chart(kind):
    """P2's 15-dim navigation error (dtheta, dv, dp, db_g, db_a) in the given chart kind: a C++ ``NavBiasChart``
    with ``plus(R, v, p, b, delta15) -> (R, v, p, b)`` and ``minus(Ra, va, pa, ba, Rb, vb, pb, bb) -> delta15``."""
    return NavBiasChart(kind)
