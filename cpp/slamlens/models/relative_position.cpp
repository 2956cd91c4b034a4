#include "slamlens/models/relative_position.hpp"

#include "slamlens/cost/storage.hpp"
#include "slamlens/lie/so3.hpp"

namespace slamlens::models {

bool RelativePositionResidual::evaluate(const double* const* values, const manifold::ChartKind* charts,
                                        double* residual, double* const* jacobians) const {
  const manifold::Pose T = cost::load_pose(values[0]);
  const Vec3 f = Eigen::Map<const Vec3>(values[1]);
  const Vec3 u = f - T.p;
  const Vec3 h = T.R.transpose() * u;
  Eigen::Map<Vec3>{residual} = S_ * (h - z_);
  if (jacobians == nullptr) return true;
  if (jacobians[0] != nullptr) {
    Eigen::Matrix<double, 3, 6> H;
    switch (charts[0]) {
      case manifold::ChartKind::TraditionalGlobal: H.leftCols<3>() = T.R.transpose() * so3::hat(u); break;
      case manifold::ChartKind::TraditionalLocal: H.leftCols<3>() = so3::hat(h); break;
      case manifold::ChartKind::RightInvariant: H.leftCols<3>() = T.R.transpose() * so3::hat(f); break;
    }
    H.rightCols<3>() = -T.R.transpose();
    Eigen::Map<Eigen::Matrix<double, 3, 6>>{jacobians[0]} = S_ * H;
  }
  if (jacobians[1] != nullptr) Eigen::Map<Mat3>{jacobians[1]} = S_ * T.R.transpose();
  return true;
}

}  // namespace slamlens::models
