"""GTSAM's navigation tangent -> slamlens' error (dtheta, dv, dp, db_g, db_a) in the traditional global chart.

GTSAM keys per frame: Pose3 X, velocity V (world-frame Vector3, additive), imuBias.ConstantBias B. Their
tangents, stacked in that key order (15):

- Pose3 (omega, rho): ``T = T_bar * Exp(omega, rho)`` (right perturbation; DESIGN.md Sec. 6: rotation first),
  to first order ``R = R_bar Exp(omega)``, ``p = p_bar + R_bar rho``;
- velocity: ``v = v_bar + dv``;
- ConstantBias: its vector is (accelerometer, gyroscope), additive.

slamlens' traditional global chart (P2 eq. 35, ``manifold.NavStateChart("traditional_global")``) perturbs the
rotation on the left, ``R = Exp(dtheta) R_bar``, and adds v, p, biases. Equating the rotations,
``Exp(dtheta) = R_bar Exp(omega) R_bar^T = Exp(R_bar omega)``, so ``dtheta = R_bar omega`` exactly, and
``dp = R_bar rho`` to first order. Covariances are linear maps of the tangent, so ``P = J P_gtsam J^T`` with the
J below (checked against central differences of GTSAM's retract in tests/test_peers_covariance.py).
"""

import numpy as np

CHART = "traditional_global"
GTSAM_ORDER = ("pose.omega", "pose.rho", "velocity", "bias.accelerometer", "bias.gyroscope")
# slamlens block -> (GTSAM block index, rotate by R_WB?)
_SOURCE = {"dtheta": (0, True), "dv": (2, False), "dp": (1, True), "db_g": (4, False), "db_a": (3, False)}
_TARGET = ("dtheta", "dv", "dp", "db_g", "db_a")


def gtsam_to_slamlens_jacobian(R_WB):
    """J (15x15) with ``delta_slamlens = J delta_gtsam`` at a state with attitude ``R_WB``."""
    R_WB = np.asarray(R_WB, dtype=float)
    J = np.zeros((15, 15))
    for row, name in enumerate(_TARGET):
        col, rotate = _SOURCE[name]
        J[3 * row:3 * row + 3, 3 * col:3 * col + 3] = R_WB if rotate else np.eye(3)
    return J


def covariance_to_slamlens(P_gtsam, R_WB):
    """15x15 joint covariance of (X, V, B) in GTSAM's tangents -> slamlens order and traditional global chart."""
    J = gtsam_to_slamlens_jacobian(R_WB)
    P = J @ np.asarray(P_gtsam, dtype=float) @ J.T
    return 0.5 * (P + P.T)


def covariance_to_gtsam(P_slamlens, R_WB):
    """The inverse map (J is orthogonal: a permutation with rotation blocks), e.g. for the initial prior."""
    J = gtsam_to_slamlens_jacobian(R_WB)
    P = J.T @ np.asarray(P_slamlens, dtype=float) @ J
    return 0.5 * (P + P.T)
