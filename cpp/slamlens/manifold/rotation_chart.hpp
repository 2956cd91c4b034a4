#pragma once
// The rotation part of the traditional charts: perturbed globally (on the left) or locally (on the right).
#include <stdexcept>

#include "slamlens/lie/so3.hpp"
#include "slamlens/manifold/chart_kind.hpp"

namespace slamlens::manifold {

inline Mat3 rotation_plus(ChartKind kind, const Mat3& R, const Vec3& dtheta) {
  switch (kind) {
    case ChartKind::TraditionalGlobal: return so3::exp(dtheta) * R;
    case ChartKind::TraditionalLocal: return R * so3::exp(dtheta);
    case ChartKind::RightInvariant: break;
  }
  throw std::logic_error("rotation_plus: a right-invariant chart acts on the whole group element, not R alone");
}

// a [-] b, the dtheta with b [+] dtheta = a.
inline Vec3 rotation_minus(ChartKind kind, const Mat3& Ra, const Mat3& Rb) {
  switch (kind) {
    case ChartKind::TraditionalGlobal: return so3::log(Ra * Rb.transpose());
    case ChartKind::TraditionalLocal: return so3::log(Rb.transpose() * Ra);
    case ChartKind::RightInvariant: break;
  }
  throw std::logic_error("rotation_minus: a right-invariant chart acts on the whole group element, not R alone");
}

}  // namespace slamlens::manifold
