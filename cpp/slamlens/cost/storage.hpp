#pragma once
// Views between a variable's raw storage (variable_kind.hpp) and the manifold value types.
#include "slamlens/cost/variable_kind.hpp"
#include "slamlens/manifold/nav_state.hpp"
#include "slamlens/manifold/pose.hpp"

namespace slamlens::cost {

inline manifold::NavState load_nav_state(const double* s) {
  return {Eigen::Map<const Mat3>(s), Eigen::Map<const Vec3>(s + 9), Eigen::Map<const Vec3>(s + 12)};
}

inline void store_nav_state(const manifold::NavState& x, double* s) {
  Eigen::Map<Mat3>{s} = x.R;
  Eigen::Map<Vec3>{s + 9} = x.v;
  Eigen::Map<Vec3>{s + 12} = x.p;
}

inline manifold::Pose load_pose(const double* s) { return {Eigen::Map<const Mat3>(s), Eigen::Map<const Vec3>(s + 9)}; }

inline void store_pose(const manifold::Pose& x, double* s) {
  Eigen::Map<Mat3>{s} = x.R;
  Eigen::Map<Vec3>{s + 9} = x.p;
}

// The body pose T_WB held by a state variable: a NavState's (R, p), or a Pose (pose-only clones).
inline manifold::Pose load_body_pose(VariableKind kind, const double* s) {
  if (kind == VariableKind::NavState) {
    const manifold::NavState x = load_nav_state(s);
    return {x.R, x.p};
  }
  return load_pose(s);
}

}  // namespace slamlens::cost
