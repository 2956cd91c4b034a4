"""First-order conversion of a 15x15 navigation covariance between charts, at the estimate.

With x_true = x_est [+]_A delta_A in chart A, the same truth in the traditional global chart is, to first
order, ``delta_G = J_A delta_A`` with (blocks in the order dtheta, dv, dp, db_g, db_a):

- traditional_global: ``J = I``;
- traditional_local (R = R_est Exp(dtheta) = Exp(R_est dtheta) R_est): ``J = diag(R_est, I, I, I, I)``;
- right_invariant (X = exp(xi) X_est ~ (I + xi^) X_est, P2 eq. 21): ``dtheta = xi_theta``,
  ``dv = xi_v - [v_est]x xi_theta``, ``dp = xi_p - [p_est]x xi_theta``, biases unchanged.

So ``delta_B = J_B^-1 J_A delta_A`` and ``P_B = T P_A T^T`` with ``T = J_B^-1 J_A``. NEES computed in the
chart the covariance was produced in needs none of this; the conversion is for comparing covariances (or
per-axis sigmas) of estimators that use different charts.
"""

import numpy as np

from slamlens import lie
from slamlens.manifold import CHART_KINDS


def to_global_jacobian(chart, R, v, p):
    """15x15 J with delta_global = J delta_chart, at the estimate (R, v, p)."""
    J = np.eye(15)
    if chart == "traditional_global":
        return J
    if chart == "traditional_local":
        J[0:3, 0:3] = R
        return J
    if chart == "right_invariant":
        J[3:6, 0:3] = -lie.so3_hat(v)
        J[6:9, 0:3] = -lie.so3_hat(p)
        return J
    raise ValueError(f"unknown chart '{chart}': expected one of {', '.join(CHART_KINDS)}")


def chart_change_jacobian(from_chart, to_chart, R, v, p):
    """15x15 T with delta_to = T delta_from (first order, at the estimate (R, v, p))."""
    J_from = to_global_jacobian(from_chart, R, v, p)
    J_to = to_global_jacobian(to_chart, R, v, p)
    return np.linalg.solve(J_to, J_from)


def convert_covariance(P, from_chart, to_chart, R, v, p):
    """The 15x15 covariance ``P`` stated in ``from_chart`` re-expressed in ``to_chart`` at (R, v, p)."""
    T = chart_change_jacobian(from_chart, to_chart, R, v, p)
    return T @ np.asarray(P, dtype=float) @ T.T
