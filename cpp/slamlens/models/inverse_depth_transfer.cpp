#include "slamlens/models/inverse_depth_transfer.hpp"

#include "slamlens/lie/so3.hpp"

namespace slamlens::models {

InverseDepthTransfer transfer_inverse_depth(const Vec3& l_source, const manifold::Pose& source,
                                            const manifold::Pose& target, const manifold::Pose& T_BC) {
  InverseDepthTransfer out;
  const double rho = l_source.z();
  if (!(rho > 0.0)) return out;
  // h and its Jacobians, as in ReprojectionResidual::evaluate.
  const Vec3 f(l_source.x(), l_source.y(), 1.0);
  const Vec3 u = source.R * (T_BC.R * f + rho * T_BC.p);
  const Vec3 w = u + rho * source.p;
  Eigen::Matrix<double, 4, 3> dh_dl = Eigen::Matrix<double, 4, 3>::Zero();
  dh_dl.block<3, 2>(0, 0) = source.R * T_BC.R.leftCols<2>();
  dh_dl.block<3, 1>(0, 2) = source.R * T_BC.p + source.p;
  dh_dl(3, 2) = 1.0;
  Eigen::Matrix<double, 4, 6> dh_ds = Eigen::Matrix<double, 4, 6>::Zero();
  dh_ds.block<3, 3>(0, 0) = -so3::hat(u);
  dh_ds.block<3, 3>(0, 3) = rho * Mat3::Identity();
  // q = rho p_Ct and its Jacobians w.r.t. h and the target pose.
  const Mat3 R_CW = T_BC.R.transpose() * target.R.transpose();
  const Vec3 q = T_BC.R.transpose() * (target.R.transpose() * (w - rho * target.p) - rho * T_BC.p);
  if (!(q.z() > 0.0)) return out;
  Eigen::Matrix<double, 3, 4> dq_dh;
  dq_dh.leftCols<3>() = R_CW;
  dq_dh.col(3) = -T_BC.R.transpose() * (target.R.transpose() * target.p + T_BC.p);
  Mat36 dq_dt;
  dq_dt.leftCols<3>() = R_CW * so3::hat(w - rho * target.p);
  dq_dt.rightCols<3>() = -rho * R_CW;
  // l_t = (q_x, q_y, rho) / q_z: dl/dq and the direct dl/drho.
  const double iz = 1.0 / q.z();
  Mat3 dl_dq = Mat3::Zero();
  dl_dq(0, 0) = iz;
  dl_dq(1, 1) = iz;
  dl_dq(0, 2) = -q.x() * iz * iz;
  dl_dq(1, 2) = -q.y() * iz * iz;
  dl_dq(2, 2) = -rho * iz * iz;
  Eigen::Matrix<double, 3, 4> dl_dh = dl_dq * dq_dh;
  dl_dh(2, 3) += iz;
  out.l = Vec3(q.x() * iz, q.y() * iz, rho * iz);
  out.d_landmark = dl_dh * dh_dl;
  out.d_source = dl_dh * dh_ds;
  out.d_target = dl_dq * dq_dt;
  out.ok = true;
  return out;
}

}  // namespace slamlens::models
