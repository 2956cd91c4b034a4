"""Charts (x [+] d, a [-] b) per variable kind (C++ ``cpp/slamlens/manifold``).

``kind`` is ``"traditional_global"`` (R = Exp(dtheta) R_bar, P2 eq. 35), ``"traditional_local"``
(R = R_bar Exp(dtheta), P1 Sec. III) or ``"right_invariant"`` (X = exp(xi) X_bar on SE_2(3), P2 eq. 21).
"""

import numpy as np

from slamlens import _core

NavStateChart = _core.manifold.NavStateChart
PoseChart = _core.manifold.PoseChart

CHART_KINDS = ("traditional_global", "traditional_local", "right_invariant")


class VectorChart:
    """Additive chart of an n-vector (Bias: n = 6, Point3: n = 3)."""

    def __init__(self, dim):
        self.dim = int(dim)

    def plus(self, x, delta):
        return (np.asarray(x, dtype=float) + np.asarray(delta, dtype=float),)

    def minus(self, a, b):
        return np.asarray(a, dtype=float) - np.asarray(b, dtype=float)


class ProductChart:
    """Product of charts; the tangent is the components' tangents concatenated in order.

    A value is a list with one entry per component, each the tuple of arrays its chart takes
    (``(R, v, p)`` for a NavState, ``(b,)`` for a vector).
    """

    def __init__(self, charts):
        self.charts = list(charts)
        self.dim = sum(c.dim for c in self.charts)

    def _split(self, delta):
        delta = np.asarray(delta, dtype=float)
        if delta.shape != (self.dim,):
            raise ValueError(f"delta has shape {delta.shape}, expected ({self.dim},)")
        offsets = np.cumsum([0] + [c.dim for c in self.charts])
        return [delta[offsets[i] : offsets[i + 1]] for i in range(len(self.charts))]

    def plus(self, value, delta):
        return [tuple(c.plus(*x, d)) for c, x, d in zip(self.charts, value, self._split(delta))]

    def minus(self, a, b):
        return np.concatenate([c.minus(*xa, *xb) for c, xa, xb in zip(self.charts, a, b)])


def nav_bias_chart(kind):
    """P2's 15-dim navigation error (dtheta, dv, dp, db_g, db_a) in the given chart kind."""
    return ProductChart([NavStateChart(kind), VectorChart(6)])
