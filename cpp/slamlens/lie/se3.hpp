#pragma once
// SE(3) with tangent ordered rotation first, xi = (phi, rho) (slamlens convention, as GTSAM's Pose3).
// T = [R t; 0 1]; exp(xi) = [Exp(phi), J_l(phi) rho; 0 1] (Barfoot & Furgale 2014, eq. 94ff, reordered).
#include <cmath>

#include "slamlens/lie/so3.hpp"

namespace slamlens::se3 {

// Barfoot & Furgale's Q(phi, rho): the off-diagonal block of the SE(3) left Jacobian,
// J_l(xi) = [J_l(phi) 0; Q(phi, rho) J_l(phi)] in (phi, rho) order. SE_2(3) reuses it for each column.
inline Mat3 q_block(const Vec3& phi, const Vec3& rho) {
  const double t2 = phi.squaredNorm();
  const double t = std::sqrt(t2);
  const Mat3 P = so3::hat(phi);
  const Mat3 V = so3::hat(rho);
  double c1, c2, c3;
  if (t < 0.1) {
    // The closed forms cancel badly for small t (c2's numerator is t^4/12 computed from O(1) terms);
    // three series terms are exact to ~1e-15 relative up to t = 0.1.
    const double t4 = t2 * t2;
    c1 = 1.0 / 6.0 - t2 / 120.0 + t4 / 5040.0;
    c2 = 1.0 / 24.0 - t2 / 720.0 + t4 / 40320.0;
    c3 = 1.0 / 120.0 - t2 / 2520.0 + t4 / 120960.0;
  } else {
    const double s = std::sin(t), c = std::cos(t);
    c1 = (t - s) / (t2 * t);
    c2 = (t2 + 2.0 * c - 2.0) / (2.0 * t2 * t2);
    c3 = (2.0 * t - 3.0 * s + t * c) / (2.0 * t2 * t2 * t);
  }
  const Mat3 PV = P * V, VP = V * P, PVP = PV * P;
  return 0.5 * V + c1 * (PV + VP + PVP) + c2 * (P * PV + VP * P - 3.0 * PVP) + c3 * (PVP * P + P * PVP);
}

inline Mat4 exp(const Vec6& xi) {
  const Vec3 phi = xi.head<3>();
  Mat4 T = Mat4::Identity();
  T.topLeftCorner<3, 3>() = so3::exp(phi);
  T.topRightCorner<3, 1>() = so3::left_jacobian(phi) * xi.tail<3>();
  return T;
}

inline Vec6 log(const Mat4& T) {
  const Vec3 phi = so3::log(T.topLeftCorner<3, 3>());
  Vec6 xi;
  xi << phi, so3::left_jacobian_inv(phi) * T.topRightCorner<3, 1>();
  return xi;
}

inline Mat4 inverse(const Mat4& T) {
  Mat4 Ti = Mat4::Identity();
  const Mat3 Rt = T.topLeftCorner<3, 3>().transpose();
  Ti.topLeftCorner<3, 3>() = Rt;
  Ti.topRightCorner<3, 1>() = -Rt * T.topRightCorner<3, 1>();
  return Ti;
}

inline Vec3 act(const Mat4& T, const Vec3& x) { return T.topLeftCorner<3, 3>() * x + T.topRightCorner<3, 1>(); }

// Hat of (phi, rho) into se(3).
inline Mat4 hat(const Vec6& xi) {
  Mat4 X = Mat4::Zero();
  X.topLeftCorner<3, 3>() = so3::hat(xi.head<3>());
  X.topRightCorner<3, 1>() = xi.tail<3>();
  return X;
}

inline Vec6 vee(const Mat4& X) {
  Vec6 xi;
  xi << so3::vee(X.topLeftCorner<3, 3>()), X.topRightCorner<3, 1>();
  return xi;
}

// Ad_T with T exp(xi) T^{-1} = exp(Ad_T xi): [R 0; t^ R R] in (phi, rho) order.
inline Mat6 adjoint(const Mat4& T) {
  const Mat3 R = T.topLeftCorner<3, 3>();
  Mat6 A = Mat6::Zero();
  A.topLeftCorner<3, 3>() = R;
  A.bottomRightCorner<3, 3>() = R;
  A.bottomLeftCorner<3, 3>() = so3::hat(T.topRightCorner<3, 1>()) * R;
  return A;
}

// exp(xi + d) ~ exp(J_l(xi) d) exp(xi).
inline Mat6 left_jacobian(const Vec6& xi) {
  const Vec3 phi = xi.head<3>();
  const Mat3 Jl = so3::left_jacobian(phi);
  Mat6 J = Mat6::Zero();
  J.topLeftCorner<3, 3>() = Jl;
  J.bottomRightCorner<3, 3>() = Jl;
  J.bottomLeftCorner<3, 3>() = q_block(phi, xi.tail<3>());
  return J;
}

inline Mat6 left_jacobian_inv(const Vec6& xi) {
  const Vec3 phi = xi.head<3>();
  const Mat3 Jli = so3::left_jacobian_inv(phi);
  Mat6 J = Mat6::Zero();
  J.topLeftCorner<3, 3>() = Jli;
  J.bottomRightCorner<3, 3>() = Jli;
  J.bottomLeftCorner<3, 3>() = -Jli * q_block(phi, xi.tail<3>()) * Jli;
  return J;
}

// exp(xi + d) ~ exp(xi) exp(J_r(xi) d); J_r(xi) = J_l(-xi).
inline Mat6 right_jacobian(const Vec6& xi) { return left_jacobian(-xi); }
inline Mat6 right_jacobian_inv(const Vec6& xi) { return left_jacobian_inv(-xi); }

}  // namespace slamlens::se3
