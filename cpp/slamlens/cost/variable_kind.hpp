#pragma once
// Variable kinds of the running cost, with their storage layout (what a residual block reads through
// `const double*`) and tangent dimension (the columns of its Jacobian block).
//
//   kind          storage (doubles)                         tangent
//   NavState      R (3x3 column-major, 9), v (3), p (3) = 15  9  (dtheta, dv, dp)
//   Bias          b_g (3), b_a (3)                  = 6      6
//   Pose          R (3x3 column-major, 9), p (3)    = 12     6  (dtheta, dp)
//   Point3        p_W (3)                           = 3      3
//   InverseDepth  (alpha, beta, rho) = (x/z, y/z, 1/z) of the point in its anchor camera = 3, tangent 3
//   Pose2         (x, y, theta)                     = 3      3  (P1's 2-D EKF example; theta additive, wrapped)
//   Point2        (x, y)                            = 2      2
//   Velocity      v_W (3)                           = 3      3  (the velocity of a NavState split into Pose +
//                                                              Velocity, cost/split_nav_state_residual.hpp)
#include <stdexcept>
#include <string>

namespace slamlens::cost {

enum class VariableKind { NavState, Bias, Pose, Point3, InverseDepth, Pose2, Point2, Velocity };

constexpr int storage_dim(VariableKind kind) {
  switch (kind) {
    case VariableKind::NavState: return 15;
    case VariableKind::Bias: return 6;
    case VariableKind::Pose: return 12;
    case VariableKind::Point3: return 3;
    case VariableKind::InverseDepth: return 3;
    case VariableKind::Pose2: return 3;
    case VariableKind::Point2: return 2;
    case VariableKind::Velocity: return 3;
  }
  return 0;
}

constexpr int tangent_dim(VariableKind kind) {
  switch (kind) {
    case VariableKind::NavState: return 9;
    case VariableKind::Bias: return 6;
    case VariableKind::Pose: return 6;
    case VariableKind::Point3: return 3;
    case VariableKind::InverseDepth: return 3;
    case VariableKind::Pose2: return 3;
    case VariableKind::Point2: return 2;
    case VariableKind::Velocity: return 3;
  }
  return 0;
}

inline const char* to_string(VariableKind kind) {
  switch (kind) {
    case VariableKind::NavState: return "nav_state";
    case VariableKind::Bias: return "bias";
    case VariableKind::Pose: return "pose";
    case VariableKind::Point3: return "point3";
    case VariableKind::InverseDepth: return "inverse_depth";
    case VariableKind::Pose2: return "pose2";
    case VariableKind::Point2: return "point2";
    case VariableKind::Velocity: return "velocity";
  }
  return "?";
}

inline VariableKind parse_variable_kind(const std::string& name) {
  if (name == "nav_state") return VariableKind::NavState;
  if (name == "bias") return VariableKind::Bias;
  if (name == "pose") return VariableKind::Pose;
  if (name == "point3") return VariableKind::Point3;
  if (name == "inverse_depth") return VariableKind::InverseDepth;
  if (name == "pose2") return VariableKind::Pose2;
  if (name == "point2") return VariableKind::Point2;
  if (name == "velocity") return VariableKind::Velocity;
  throw std::invalid_argument("unknown variable kind '" + name +
                              "': expected nav_state, bias, pose, point3, inverse_depth, pose2, point2 or velocity");
}

}  // namespace slamlens::cost
