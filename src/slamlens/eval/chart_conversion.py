"""First-order conversion of a 15x15 navigation covariance between charts, at the estimate.

With x_true = x_est [+]_A delta_A in chart A, the same truth in the traditional global chart is, to first
order, ``delta_G = J_A delta_A``; the nav-state block of ``J_A`` is the C++ ``nav_chart_to_global``
(``slamlens.manifold``; traditional_local: ``dtheta_G = R_est dtheta``; right_invariant, P2 eq. 21 to first
order: ``dv = xi_v - [v_est]x xi_theta``, ``dp = xi_p - [p_est]x xi_theta``) and the biases are additive in
every chart. So ``delta_B = J_B^-1 J_A delta_A`` and ``P_B = T P_A T^T`` with ``T = J_B^-1 J_A``.

NEES computed in the chart the covariance was produced in needs none of this; the conversion is for comparing
covariances (or per-axis sigmas) of estimators that use different charts.
"""

import numpy as np

from slamlens import manifold


def chart_change_jacobian(from_chart, to_chart, R, v, p):
    """15x15 T with delta_to = T delta_from (first order, at the estimate (R, v, p))."""
    R, v, p = (np.asarray(a, dtype=float) for a in (R, v, p))
    T = np.eye(15)
    T[:9, :9] = manifold.nav_global_to_chart(to_chart, R, v, p) @ manifold.nav_chart_to_global(from_chart, R, v, p)
    return T


def convert_covariance(P, from_chart, to_chart, R, v, p):
    """The 15x15 covariance ``P`` stated in ``from_chart`` re-expressed in ``to_chart`` at (R, v, p)."""
    T = chart_change_jacobian(from_chart, to_chart, R, v, p)
    return T @ np.asarray(P, dtype=float) @ T.T
