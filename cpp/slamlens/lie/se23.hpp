#pragma once
// SE_2(3), the group of "extended poses" X = [R v p; 0 1 0; 0 0 1] (Barrau & Bonnabel 2017),
// with tangent xi = (dtheta, dv, dp), rotation first, as in P2 (eq. 22-23).
#include "slamlens/lie/se3.hpp"

namespace slamlens::se23 {

using Vec = Vec9;

// P2 eq. (23): exp(xi) = [Exp(dtheta), J_l(dtheta) dv, J_l(dtheta) dp; 0 1 0; 0 0 1].
inline Mat5 exp(const Vec9& xi) {
  const Vec3 phi = xi.head<3>();
  const Mat3 Jl = so3::left_jacobian(phi);
  Mat5 X = Mat5::Identity();
  X.topLeftCorner<3, 3>() = so3::exp(phi);
  X.block<3, 1>(0, 3) = Jl * xi.segment<3>(3);
  X.block<3, 1>(0, 4) = Jl * xi.segment<3>(6);
  return X;
}

inline Vec9 log(const Mat5& X) {
  const Vec3 phi = so3::log(X.topLeftCorner<3, 3>());
  const Mat3 Jli = so3::left_jacobian_inv(phi);
  Vec9 xi;
  xi << phi, Jli * X.block<3, 1>(0, 3), Jli * X.block<3, 1>(0, 4);
  return xi;
}

inline Mat5 make(const Mat3& R, const Vec3& v, const Vec3& p) {
  Mat5 X = Mat5::Identity();
  X.topLeftCorner<3, 3>() = R;
  X.block<3, 1>(0, 3) = v;
  X.block<3, 1>(0, 4) = p;
  return X;
}

inline Mat5 inverse(const Mat5& X) {
  const Mat3 Rt = X.topLeftCorner<3, 3>().transpose();
  return make(Rt, -Rt * X.block<3, 1>(0, 3), -Rt * X.block<3, 1>(0, 4));
}

inline Mat5 hat(const Vec9& xi) {
  Mat5 A = Mat5::Zero();
  A.topLeftCorner<3, 3>() = so3::hat(xi.head<3>());
  A.block<3, 1>(0, 3) = xi.segment<3>(3);
  A.block<3, 1>(0, 4) = xi.segment<3>(6);
  return A;
}

inline Vec9 vee(const Mat5& A) {
  Vec9 xi;
  xi << so3::vee(A.topLeftCorner<3, 3>()), A.block<3, 1>(0, 3), A.block<3, 1>(0, 4);
  return xi;
}

// Ad_X = [R 0 0; v^ R R 0; p^ R 0 R].
inline Mat9 adjoint(const Mat5& X) {
  const Mat3 R = X.topLeftCorner<3, 3>();
  Mat9 A = Mat9::Zero();
  A.block<3, 3>(0, 0) = R;
  A.block<3, 3>(3, 3) = R;
  A.block<3, 3>(6, 6) = R;
  A.block<3, 3>(3, 0) = so3::hat(X.block<3, 1>(0, 3)) * R;
  A.block<3, 3>(6, 0) = so3::hat(X.block<3, 1>(0, 4)) * R;
  return A;
}

// exp(xi + d) ~ exp(J_l(xi) d) exp(xi); the v and p columns each get SE(3)'s Q block.
inline Mat9 left_jacobian(const Vec9& xi) {
  const Vec3 phi = xi.head<3>();
  const Mat3 Jl = so3::left_jacobian(phi);
  Mat9 J = Mat9::Zero();
  J.block<3, 3>(0, 0) = Jl;
  J.block<3, 3>(3, 3) = Jl;
  J.block<3, 3>(6, 6) = Jl;
  J.block<3, 3>(3, 0) = se3::q_block(phi, xi.segment<3>(3));
  J.block<3, 3>(6, 0) = se3::q_block(phi, xi.segment<3>(6));
  return J;
}

inline Mat9 left_jacobian_inv(const Vec9& xi) {
  const Vec3 phi = xi.head<3>();
  const Mat3 Jli = so3::left_jacobian_inv(phi);
  Mat9 J = Mat9::Zero();
  J.block<3, 3>(0, 0) = Jli;
  J.block<3, 3>(3, 3) = Jli;
  J.block<3, 3>(6, 6) = Jli;
  J.block<3, 3>(3, 0) = -Jli * se3::q_block(phi, xi.segment<3>(3)) * Jli;
  J.block<3, 3>(6, 0) = -Jli * se3::q_block(phi, xi.segment<3>(6)) * Jli;
  return J;
}

inline Mat9 right_jacobian(const Vec9& xi) { return left_jacobian(-xi); }
inline Mat9 right_jacobian_inv(const Vec9& xi) { return left_jacobian_inv(-xi); }

}  // namespace slamlens::se23
