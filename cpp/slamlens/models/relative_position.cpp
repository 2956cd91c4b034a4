#include "slamlens/models/relative_position.hpp"

#include "slamlens/cost/storage.hpp"
#include "slamlens/lie/so3.hpp"
#include "slamlens/manifold/chart_jacobians.hpp"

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
    H.rightCols<3>() = -T.R.transpose();
    H.leftCols<3>() = manifold::rotation_columns_in_chart<3>(charts[0], T.R, T.p, T.R.transpose() * so3::hat(u),
                                                             H.rightCols<3>());
    Eigen::Map<Eigen::Matrix<double, 3, 6>>{jacobians[0]} = S_ * H;
  }
  if (jacobians[1] != nullptr) Eigen::Map<Mat3>{jacobians[1]} = S_ * T.R.transpose();
  return true;
}

}  // namespace slamlens::models
