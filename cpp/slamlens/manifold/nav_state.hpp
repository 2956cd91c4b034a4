#pragma once
// NavState (R, v, p) = (R_WB, v_WB, p_WB) and its charts; tangent order (dtheta, dv, dp) as in P2.
#include "slamlens/lie/se23.hpp"
#include "slamlens/manifold/rotation_chart.hpp"

namespace slamlens::manifold {

struct NavState {
  Mat3 R = Mat3::Identity();
  Vec3 v = Vec3::Zero();
  Vec3 p = Vec3::Zero();
};

struct NavStateChart {
  static constexpr int kDim = 9;
  using Value = NavState;
  using Tangent = Vec9;
  ChartKind kind = ChartKind::TraditionalGlobal;

  Value plus(const Value& x, const Tangent& d) const {
    if (kind == ChartKind::RightInvariant) {
      // P2 eq. (21): X = exp(xi) X_bar.
      const Mat5 X = se23::exp(d) * se23::make(x.R, x.v, x.p);
      return {X.topLeftCorner<3, 3>(), X.block<3, 1>(0, 3), X.block<3, 1>(0, 4)};
    }
    return {rotation_plus(kind, x.R, d.head<3>()), x.v + d.segment<3>(3), x.p + d.segment<3>(6)};
  }

  // a [-] b: the d with b [+] d = a (P2 eq. 35 for the traditional chart, eq. 50 for the right-invariant one).
  Tangent minus(const Value& a, const Value& b) const {
    Tangent d;
    if (kind == ChartKind::RightInvariant) {
      d = se23::log(se23::make(a.R, a.v, a.p) * se23::inverse(se23::make(b.R, b.v, b.p)));
    } else {
      d << rotation_minus(kind, a.R, b.R), a.v - b.v, a.p - b.p;
    }
    return d;
  }
};

}  // namespace slamlens::manifold
