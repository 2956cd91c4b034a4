#pragma once
// Unit quaternions <-> rotation matrices.
// Hamilton convention, stored (w, x, y, z) as everywhere in slamlens (DESIGN.md Sec. 3).
// JPL helpers exist only for checking P1's formulas, which use JPL quaternions (Trawny & Roumeliotis 2005).
#include <cmath>

#include "slamlens/lie/types.hpp"

namespace slamlens {

// R(q) for a Hamilton quaternion q = (w, x, y, z); q need not be normalized.
inline Mat3 quat_to_rot(const Vec4& q_wxyz) {
  const Vec4 q = q_wxyz.normalized();
  const double w = q(0), x = q(1), y = q(2), z = q(3);
  Mat3 R;
  R << 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),  //
      2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),   //
      2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y);
  return R;
}

// Shepperd's method: pick the largest of (w, x, y, z) to divide by, so no branch loses precision.
// Returns the unit quaternion with w >= 0.
inline Vec4 rot_to_quat(const Mat3& R) {
  const double tr = R.trace();
  Vec4 q;
  if (tr >= R(0, 0) && tr >= R(1, 1) && tr >= R(2, 2)) {
    const double s = 2.0 * std::sqrt(1.0 + tr);
    q << 0.25 * s, (R(2, 1) - R(1, 2)) / s, (R(0, 2) - R(2, 0)) / s, (R(1, 0) - R(0, 1)) / s;
  } else if (R(0, 0) >= R(1, 1) && R(0, 0) >= R(2, 2)) {
    const double s = 2.0 * std::sqrt(1.0 + R(0, 0) - R(1, 1) - R(2, 2));
    q << (R(2, 1) - R(1, 2)) / s, 0.25 * s, (R(0, 1) + R(1, 0)) / s, (R(0, 2) + R(2, 0)) / s;
  } else if (R(1, 1) >= R(2, 2)) {
    const double s = 2.0 * std::sqrt(1.0 + R(1, 1) - R(0, 0) - R(2, 2));
    q << (R(0, 2) - R(2, 0)) / s, (R(0, 1) + R(1, 0)) / s, 0.25 * s, (R(1, 2) + R(2, 1)) / s;
  } else {
    const double s = 2.0 * std::sqrt(1.0 + R(2, 2) - R(0, 0) - R(1, 1));
    q << (R(1, 0) - R(0, 1)) / s, (R(0, 2) + R(2, 0)) / s, (R(1, 2) + R(2, 1)) / s, 0.25 * s;
  }
  q.normalize();
  if (q(0) < 0.0) q = -q;
  return q;
}

// JPL quaternion q = (x, y, z, w) with C(q) = (2w^2 - 1) I - 2 w [q_vec]x + 2 q_vec q_vec^T,
// the transpose of the Hamilton matrix of the same four numbers.
inline Mat3 jpl_quat_to_rot(const Vec4& q_xyzw) {
  const Vec4 hamilton(q_xyzw(3), q_xyzw(0), q_xyzw(1), q_xyzw(2));
  return quat_to_rot(hamilton).transpose();
}

inline Vec4 rot_to_jpl_quat(const Mat3& C) {
  const Vec4 h = rot_to_quat(C.transpose());
  return Vec4(h(1), h(2), h(3), h(0));
}

}  // namespace slamlens
