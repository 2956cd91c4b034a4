"""Navigation-state errors in the chart a covariance is stated in, error order (dtheta, dv, dp, db_g, db_a).

The error of an estimate x_est against the truth x_true is ``delta = x_true [-] x_est``, the tangent vector with
``x_est [+] delta = x_true``, so it lives where the estimator's 15x15 covariance lives. By chart kind:

- ``traditional_global`` (P2 eq. 35, R = Exp(dtheta) R_bar): ``dtheta = Log(R_true R_est^T)``, other parts
  differences ``v_true - v_est``, ``p_true - p_est``, ``b_true - b_est``. This is the chart that matches a
  15x15 covariance ordered (dtheta, dv, dp, db_g, db_a) with a world-frame attitude error, slamlens' default.
- ``traditional_local`` (P1 Sec. III; Forster et al. and GTSAM, R = R_bar Exp(dtheta)):
  ``dtheta = Log(R_est^T R_true)`` (body frame), the rest as above.
- ``right_invariant`` (P2 eq. 21, X = exp(xi) X_bar on SE_2(3)): ``(dtheta, dv, dp) = log(X_true X_est^-1)``,
  biases additive.

The rotation error angle |dtheta| is the same in all three charts; the position part differs for the
right-invariant one (it is J_l(dtheta)^-1 (p_true - Exp(dtheta) p_est)).
"""

import numpy as np

from slamlens.lie import rotations_from_quaternions
from slamlens.manifold import CHART_KINDS, nav_bias_chart

# Index sets into the 15-dim error for the NEES/RMSE components of P2 eqs. 26-27.
ORIENTATION = np.arange(0, 3)
VELOCITY = np.arange(3, 6)
POSITION = np.arange(6, 9)
POSE = np.concatenate([ORIENTATION, POSITION])  # P2's dT_WB = (dp, dtheta), 6 dof
GYRO_BIAS = np.arange(9, 12)
ACCEL_BIAS = np.arange(12, 15)


def state_errors(truth, est, chart="traditional_global"):
    """(N, 15) errors ``truth [-] est`` of two full NavStates already associated frame by frame."""
    if chart not in CHART_KINDS:
        raise ValueError(f"unknown chart '{chart}': expected one of {', '.join(CHART_KINDS)}")
    if len(truth) != len(est):
        raise ValueError(f"state series are not associated: {len(truth)} and {len(est)} frames")
    product = nav_bias_chart(chart)
    R_true = rotations_from_quaternions(truth.q_wxyz)
    R_est = rotations_from_quaternions(est.q_wxyz)
    b_true = np.hstack([truth.b_g, truth.b_a])
    b_est = np.hstack([est.b_g, est.b_a])
    errors = np.empty((len(est), 15))
    for k in range(len(est)):
        errors[k] = product.minus(R_true[k], truth.v[k], truth.p[k], b_true[k], R_est[k], est.v[k], est.p[k], b_est[k])
    return errors
