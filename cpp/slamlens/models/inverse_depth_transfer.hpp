#pragma once
// Moving an anchored inverse-depth landmark (P2 eq. 42) from one anchor camera to another: the same world point
//     h = (w, rho) = (R_s (R_BC f + rho p_BC) + rho p_s, rho),  f = (alpha, beta, 1)    (anchor s, landmark l_s)
//     q = R_BC^T (R_t^T (w - rho p_t) - rho p_BC) = rho p_Ct                            (camera of body pose t)
//     l_t = (q_x / q_z, q_y / q_z, rho / q_z)                       (inverse depth of p_Ct, as inverse_depth_from_point)
// with the Jacobians of l_t w.r.t. l_s and w.r.t. both body poses in the traditional-global chart (dtheta, dp):
// R = exp(dtheta) R_bar, p = p_bar + dp -- the chart ReprojectionResidual differentiates in; convert with
// chart_jacobians.hpp. The engine uses it to re-anchor a landmark whose anchor leaves the window
// (running_cost_reanchor.cpp): l_s -> l_t is a bijection for fixed poses, so it is an exact change of variables.
#include "slamlens/lie/types.hpp"
#include "slamlens/manifold/pose.hpp"

namespace slamlens::models {

using Mat36 = Eigen::Matrix<double, 3, 6>;

struct InverseDepthTransfer {
  bool ok = false;           // false when the point is not in front of the target camera (q_z <= 0) or rho <= 0
  Vec3 l = Vec3::Zero();     // l_t
  Mat3 d_landmark = Mat3::Zero();  // d l_t / d l_s
  Mat36 d_source = Mat36::Zero();  // d l_t / d (dtheta_s, dp_s)
  Mat36 d_target = Mat36::Zero();  // d l_t / d (dtheta_t, dp_t)
};

// Both anchors use the same camera extrinsics T_BC (the engine anchors in the left camera).
InverseDepthTransfer transfer_inverse_depth(const Vec3& l_source, const manifold::Pose& source,
                                            const manifold::Pose& target, const manifold::Pose& T_BC);

}  // namespace slamlens::models
