#include "slamlens/models/planar/unicycle.hpp"

#include <cmath>

#include "slamlens/cost/variable_chart.hpp"

namespace slamlens::models::planar {

UnicycleResidual::UnicycleResidual(double v, double omega, double dt, const Mat3& sqrt_information)
    : v_(v), omega_(omega), dt_(dt), S_(sqrt_information) {}

Vec3 UnicycleResidual::predict(const Vec3& x) const {
  return {x(0) + v_ * dt_ * std::cos(x(2)), x(1) + v_ * dt_ * std::sin(x(2)), x(2) + omega_ * dt_};
}

Mat3 UnicycleResidual::predict_jacobian(const Vec3& x) const {
  Mat3 G = Mat3::Identity();
  G(0, 2) = -v_ * dt_ * std::sin(x(2));
  G(1, 2) = v_ * dt_ * std::cos(x(2));
  return G;
}

bool UnicycleResidual::evaluate(const double* const* values, const manifold::ChartKind* charts, double* residual,
                                double* const* jacobians) const {
  const Vec3 x0 = Eigen::Map<const Vec3>(values[0]);
  const Vec3 g = predict(x0);
  Vec3 d;
  // Pose2's chart is additive with the heading wrapped, so x1 [-] g has Jacobian +I in x1 and -G in x0.
  cost::storage_minus(cost::VariableKind::Pose2, charts[1], values[1], g.data(), d.data());
  Eigen::Map<Vec3>{residual} = S_ * d;
  if (jacobians != nullptr) {
    if (jacobians[0] != nullptr) Eigen::Map<Mat3>{jacobians[0]} = -S_ * predict_jacobian(x0);
    if (jacobians[1] != nullptr) Eigen::Map<Mat3>{jacobians[1]} = S_;
  }
  return true;
}

}  // namespace slamlens::models::planar
