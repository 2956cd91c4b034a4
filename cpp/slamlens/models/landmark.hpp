#pragma once
// Landmark parameterizations: a point p_A in its anchor camera and its inverse depth (alpha, beta, rho) =
// (x/z, y/z, 1/z) (the InverseDepth storage of cost/variable_kind.hpp; P2 eq. 42's f_l up to scale).
#include <stdexcept>

#include "slamlens/lie/types.hpp"

namespace slamlens::models {

inline Vec3 inverse_depth_from_point(const Vec3& p_A) {
  if (!(p_A.z() > 0.0)) throw std::invalid_argument("inverse_depth_from_point: the point must have z > 0");
  return Vec3(p_A.x() / p_A.z(), p_A.y() / p_A.z(), 1.0 / p_A.z());
}

inline Vec3 point_from_inverse_depth(const Vec3& l) {
  if (!(l.z() > 0.0)) throw std::invalid_argument("point_from_inverse_depth: rho must be > 0 (finite depth)");
  return Vec3(l.x(), l.y(), 1.0) / l.z();
}

}  // namespace slamlens::models
