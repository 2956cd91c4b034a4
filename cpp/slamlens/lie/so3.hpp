#pragma once
// SO(3): hat/vee, exponential and logarithm, left and right Jacobians and their inverses
// (Barfoot & Furgale 2014; Barfoot, "State Estimation for Robotics", Sec. 7.1).
//
// Coefficients are written in cancellation-free forms ((1 - cos t)/t^2 = sin^2(t/2) / (t^2/2)), and the
// ones that still cancel switch to a Taylor series below kSeriesAngle, so every map stays finite and
// accurate to round-off as theta -> 0 (small inter-frame rotations are the common case). The logarithm
// goes through the unit quaternion so that it is also stable at theta -> pi.
#include <cmath>

#include "slamlens/lie/quaternion.hpp"
#include "slamlens/lie/types.hpp"

namespace slamlens::so3 {

inline constexpr double kSmallAngle = 1e-5;
inline constexpr double kSeriesAngle = 1e-2;

// (1 - cos t) / t^2 without cancellation.
inline double one_minus_cos_over_t2(double t) {
  if (t < kSmallAngle) return 0.5 - t * t / 24.0;
  const double s = std::sin(0.5 * t) / t;
  return 2.0 * s * s;
}

inline Mat3 hat(const Vec3& w) {
  Mat3 W;
  W << 0.0, -w.z(), w.y(),  //
      w.z(), 0.0, -w.x(),   //
      -w.y(), w.x(), 0.0;
  return W;
}

inline Vec3 vee(const Mat3& W) { return Vec3(W(2, 1), W(0, 2), W(1, 0)); }

// Exp(w) = I + sin(t)/t W + (1 - cos t)/t^2 W^2 (Rodrigues).
inline Mat3 exp(const Vec3& w) {
  const double t2 = w.squaredNorm();
  const double t = std::sqrt(t2);
  const Mat3 W = hat(w);
  const double a = t < kSmallAngle ? 1.0 - t2 / 6.0 : std::sin(t) / t;
  return Mat3::Identity() + a * W + one_minus_cos_over_t2(t) * W * W;
}

// Log(R) in [0, pi], via the Hamilton quaternion with w >= 0:
// theta = 2 atan2(|q_vec|, q_w), w = theta * q_vec / |q_vec|.
inline Vec3 log(const Mat3& R) {
  const Vec4 q = rot_to_quat(R);  // (w, x, y, z), w >= 0
  const Vec3 qv = q.tail<3>();
  const double n = qv.norm();
  const double qw = q(0);
  double scale;
  if (n < kSmallAngle * 0.5) {
    // 2 atan(n / w) / n = 2/w (1 - n^2 / (3 w^2)) + O(n^4); w ~ 1 here.
    scale = 2.0 / qw * (1.0 - n * n / (3.0 * qw * qw));
  } else {
    scale = 2.0 * std::atan2(n, qw) / n;
  }
  return scale * qv;
}

// J_l(w) = I + (1 - cos t)/t^2 W + (t - sin t)/t^3 W^2; satisfies Exp(w + d) ~ Exp(J_l d) Exp(w).
inline Mat3 left_jacobian(const Vec3& w) {
  const double t2 = w.squaredNorm();
  const double t = std::sqrt(t2);
  const Mat3 W = hat(w);
  const double b = t < kSeriesAngle ? 1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0 : (t - std::sin(t)) / (t2 * t);
  return Mat3::Identity() + one_minus_cos_over_t2(t) * W + b * W * W;
}

// J_l^{-1}(w) = I - W/2 + (1/t^2 - cot(t/2)/(2t)) W^2; the cot form stays finite at t = pi.
inline Mat3 left_jacobian_inv(const Vec3& w) {
  const double t2 = w.squaredNorm();
  const double t = std::sqrt(t2);
  const Mat3 W = hat(w);
  const double c = t < kSeriesAngle ? 1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0
                                     : 1.0 / t2 - std::cos(0.5 * t) / (2.0 * t * std::sin(0.5 * t));
  return Mat3::Identity() - 0.5 * W + c * W * W;
}

// J_r(w) = J_l(-w); satisfies Exp(w + d) ~ Exp(w) Exp(J_r d).
inline Mat3 right_jacobian(const Vec3& w) { return left_jacobian(-w); }
inline Mat3 right_jacobian_inv(const Vec3& w) { return left_jacobian_inv(-w); }

// Re-orthonormalize a rotation that accumulated round-off (polar projection via the quaternion).
inline Mat3 normalized(const Mat3& R) { return quat_to_rot(rot_to_quat(R)); }

}  // namespace slamlens::so3
