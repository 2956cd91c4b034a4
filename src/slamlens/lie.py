"""Lie groups SO(3), SE(3), SE_2(3) (C++ ``cpp/slamlens/lie``).

Tangent vectors are rotation first: SE(3) ``(phi, rho)``, SE_2(3) ``(dtheta, dv, dp)``.
Quaternions are Hamilton ``(w, x, y, z)``; ``jpl_*`` helpers exist for P1's formulas only.
"""

from slamlens import _core
from slamlens._wrap import export_all

__all__ = [
    "so3_hat", "so3_vee", "so3_exp", "so3_log",
    "so3_left_jacobian", "so3_right_jacobian", "so3_left_jacobian_inv", "so3_right_jacobian_inv",
    "se3_hat", "se3_vee", "se3_exp", "se3_log", "se3_inverse", "se3_adjoint", "se3_act",
    "se3_left_jacobian", "se3_right_jacobian", "se3_left_jacobian_inv", "se3_right_jacobian_inv",
    "se23_hat", "se23_vee", "se23_exp", "se23_log", "se23_inverse", "se23_adjoint",
    "se23_left_jacobian", "se23_right_jacobian", "se23_left_jacobian_inv", "se23_right_jacobian_inv",
    "quat_to_rot", "rot_to_quat", "jpl_quat_to_rot", "rot_to_jpl_quat",
]  # fmt: skip

export_all(_core.lie, __all__, globals())
