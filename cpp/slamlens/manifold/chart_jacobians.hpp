#pragma once
// The charts' Jacobians. First-order conversions between a variable's chart tangent and the traditional-global one, at a point x:
//     d_global = chart_to_global(kind, x) * d_chart     (the derivative of (x [+]_chart d) [-]_global x at d = 0)
// Residuals differentiate once, in the global chart, and multiply by this matrix to give the Jacobian w.r.t.
// the chart the variable actually uses (ResidualBlock contract).
//   traditional_local:  dtheta_global = R dtheta_local
//   right_invariant:    X = exp(xi) X_bar (P2 eq. 21) gives dtheta = xi_theta, dv = xi_v - v^ xi_theta,
//                       dp = xi_p - p^ xi_theta (first order of P2 eq. 23).
//
// And the derivative of the chart's minus, D = d((x [+] d) [-] x0) / dd at d = 0 (identity at x = x0; a prior
// r = S (x [-] x0) has the Jacobian S D):
//   traditional global rotation: J_l^{-1}(e), e = log(R R0^T);  local: J_r^{-1}(e), e = log(R0^T R);
//   right-invariant SE(3) / SE_2(3): J_l^{-1}(xi), xi = log(X X0^{-1}).
#include "slamlens/lie/se23.hpp"
#include "slamlens/lie/se3.hpp"
#include "slamlens/lie/so3.hpp"
#include "slamlens/manifold/chart_kind.hpp"
#include "slamlens/manifold/nav_state.hpp"
#include "slamlens/manifold/pose.hpp"

namespace slamlens::manifold {

namespace detail {

// [R' 0 0; s v^ I 0; s p^ 0 I] patterns: chart_to_global is (R' = R, s = -1), its inverse (R' = R^T, s = +1).
inline Mat9 nav_conversion(ChartKind chart, const NavState& x, bool to_global) {
  Mat9 T = Mat9::Identity();
  const double s = to_global ? -1.0 : 1.0;
  switch (chart) {
    case ChartKind::TraditionalGlobal: break;
    case ChartKind::TraditionalLocal:
      T.block<3, 3>(0, 0) = to_global ? Mat3(x.R) : Mat3(x.R.transpose());
      break;
    case ChartKind::RightInvariant:
      T.block<3, 3>(3, 0) = s * so3::hat(x.v);
      T.block<3, 3>(6, 0) = s * so3::hat(x.p);
      break;
  }
  return T;
}

}  // namespace detail

inline Mat9 nav_chart_to_global(ChartKind chart, const NavState& x) {
  return detail::nav_conversion(chart, x, true);
}

// The inverse map, d_chart = global_to_chart * d_global.
inline Mat9 nav_global_to_chart(ChartKind chart, const NavState& x) {
  return detail::nav_conversion(chart, x, false);
}

// Poses: tangent (dtheta, dp); the right-invariant pose chart is SE(3)'s T = exp(xi) T_bar.
inline Mat6 pose_chart_to_global(ChartKind chart, const Pose& x) {
  Mat6 T = Mat6::Identity();
  switch (chart) {
    case ChartKind::TraditionalGlobal: break;
    case ChartKind::TraditionalLocal: T.block<3, 3>(0, 0) = x.R; break;
    case ChartKind::RightInvariant: T.block<3, 3>(3, 0) = -so3::hat(x.p); break;
  }
  return T;
}

// The rotation columns, in the chart, of a Jacobian given w.r.t. the global (dtheta, dp) as J_theta, J_p, of a
// residual that does not depend on a velocity: J_theta_chart = [J_theta J_p] * (the rotation columns of
// pose_chart_to_global), i.e. J_theta R (traditional local) or J_theta - J_p p^ (right-invariant; a NavState's
// -v^ block meets J_v = 0). The position columns stay J_p in every chart.
template <int Rows>
Eigen::Matrix<double, Rows, 3> rotation_columns_in_chart(ChartKind chart, const Mat3& R, const Vec3& p,
                                                         const Eigen::Matrix<double, Rows, 3>& J_theta,
                                                         const Eigen::Matrix<double, Rows, 3>& J_p) {
  switch (chart) {
    case ChartKind::TraditionalGlobal: break;
    case ChartKind::TraditionalLocal: return J_theta * R;
    case ChartKind::RightInvariant: return J_theta - J_p * so3::hat(p);
  }
  return J_theta;
}

namespace detail {

inline Mat3 rotation_minus_jacobian(ChartKind chart, const Mat3& R, const Mat3& R0) {
  if (chart == ChartKind::TraditionalLocal) return so3::right_jacobian_inv(so3::log(R0.transpose() * R));
  return so3::left_jacobian_inv(so3::log(R * R0.transpose()));
}

}  // namespace detail

inline Mat9 nav_minus_jacobian(ChartKind chart, const NavState& x, const NavState& x0) {
  if (chart == ChartKind::RightInvariant) {
    return se23::left_jacobian_inv(se23::log(se23::make(x.R, x.v, x.p) * se23::inverse(se23::make(x0.R, x0.v, x0.p))));
  }
  Mat9 D = Mat9::Identity();
  D.topLeftCorner<3, 3>() = detail::rotation_minus_jacobian(chart, x.R, x0.R);
  return D;
}

inline Mat6 pose_minus_jacobian(ChartKind chart, const Pose& x, const Pose& x0) {
  if (chart == ChartKind::RightInvariant) return se3::left_jacobian_inv(se3::log(to_matrix(x) * se3::inverse(to_matrix(x0))));
  Mat6 D = Mat6::Identity();
  D.topLeftCorner<3, 3>() = detail::rotation_minus_jacobian(chart, x.R, x0.R);
  return D;
}

}  // namespace slamlens::manifold
