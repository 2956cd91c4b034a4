#pragma once
// First-order conversions between a variable's chart tangent and the traditional-global one, at a point x:
//     d_global = chart_to_global(kind, x) * d_chart     (the derivative of (x [+]_chart d) [-]_global x at d = 0)
// Residuals differentiate once, in the global chart, and multiply by this matrix to give the Jacobian w.r.t.
// the chart the variable actually uses (ResidualBlock contract).
//   traditional_local:  dtheta_global = R dtheta_local
//   right_invariant:    X = exp(xi) X_bar (P2 eq. 21) gives dtheta = xi_theta, dv = xi_v - v^ xi_theta,
//                       dp = xi_p - p^ xi_theta (first order of P2 eq. 23).
#include "slamlens/lie/so3.hpp"
#include "slamlens/manifold/chart_kind.hpp"
#include "slamlens/manifold/nav_state.hpp"
#include "slamlens/manifold/pose.hpp"

namespace slamlens::models {

namespace detail {

// [R' 0 0; s v^ I 0; s p^ 0 I] patterns: chart_to_global is (R' = R, s = -1), its inverse (R' = R^T, s = +1).
inline Mat9 nav_conversion(manifold::ChartKind chart, const manifold::NavState& x, bool to_global) {
  Mat9 T = Mat9::Identity();
  const double s = to_global ? -1.0 : 1.0;
  switch (chart) {
    case manifold::ChartKind::TraditionalGlobal: break;
    case manifold::ChartKind::TraditionalLocal:
      T.block<3, 3>(0, 0) = to_global ? Mat3(x.R) : Mat3(x.R.transpose());
      break;
    case manifold::ChartKind::RightInvariant:
      T.block<3, 3>(3, 0) = s * so3::hat(x.v);
      T.block<3, 3>(6, 0) = s * so3::hat(x.p);
      break;
  }
  return T;
}

}  // namespace detail

inline Mat9 nav_chart_to_global(manifold::ChartKind chart, const manifold::NavState& x) {
  return detail::nav_conversion(chart, x, true);
}

// The inverse map, d_chart = global_to_chart * d_global.
inline Mat9 nav_global_to_chart(manifold::ChartKind chart, const manifold::NavState& x) {
  return detail::nav_conversion(chart, x, false);
}

// Poses: tangent (dtheta, dp); the right-invariant pose chart is SE(3)'s T = exp(xi) T_bar.
inline Mat6 pose_chart_to_global(manifold::ChartKind chart, const manifold::Pose& x) {
  Mat6 T = Mat6::Identity();
  switch (chart) {
    case manifold::ChartKind::TraditionalGlobal: break;
    case manifold::ChartKind::TraditionalLocal: T.block<3, 3>(0, 0) = x.R; break;
    case manifold::ChartKind::RightInvariant: T.block<3, 3>(3, 0) = -so3::hat(x.p); break;
  }
  return T;
}

}  // namespace slamlens::models
