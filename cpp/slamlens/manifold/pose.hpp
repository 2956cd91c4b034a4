#pragma once
// Pose (R, p) = T_WB and its charts; tangent order (dtheta, dp).
// The right-invariant pose chart is SE(3)'s T = exp(xi) T_bar, the pose part of P2's eq. (21).
#include "slamlens/lie/se3.hpp"
#include "slamlens/manifold/rotation_chart.hpp"

namespace slamlens::manifold {

struct Pose {
  Mat3 R = Mat3::Identity();
  Vec3 p = Vec3::Zero();
};

inline Mat4 to_matrix(const Pose& x) {
  Mat4 T = Mat4::Identity();
  T.topLeftCorner<3, 3>() = x.R;
  T.topRightCorner<3, 1>() = x.p;
  return T;
}

struct PoseChart {
  static constexpr int kDim = 6;
  using Value = Pose;
  using Tangent = Vec6;
  ChartKind kind = ChartKind::TraditionalGlobal;

  Value plus(const Value& x, const Tangent& d) const {
    if (kind == ChartKind::RightInvariant) {
      const Mat4 T = se3::exp(d) * to_matrix(x);
      return {T.topLeftCorner<3, 3>(), T.topRightCorner<3, 1>()};
    }
    return {rotation_plus(kind, x.R, d.head<3>()), x.p + d.tail<3>()};
  }

  Tangent minus(const Value& a, const Value& b) const {
    Tangent d;
    if (kind == ChartKind::RightInvariant) {
      d = se3::log(to_matrix(a) * se3::inverse(to_matrix(b)));
    } else {
      d << rotation_minus(kind, a.R, b.R), a.p - b.p;
    }
    return d;
  }
};

}  // namespace slamlens::manifold
