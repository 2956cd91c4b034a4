#pragma once
// P1 App. C2: a 2-D point feature f observed from a Pose2 x = (p, theta).
//   Frame::World (P1's map exactly):       h(x, f) = f - p
//   Frame::Body  (the usual EKF-SLAM one): h(x, f) = R(theta)^T (f - p)
// residual r = S (h(x, f) - z), S the square-root information of Sigma_v. Both have the inverse observation map
// l(x, z) = p + z, resp. p + R(theta) z, that EKF feature augmentation uses (P1 Alg. 6).
#include <Eigen/Core>

#include "slamlens/cost/residual_block.hpp"
#include "slamlens/lie/types.hpp"

namespace slamlens::models::planar {

enum class ObservationFrame { World, Body };

class PointObservationResidual final : public cost::ResidualBlock {
 public:
  PointObservationResidual(const Vec2& z, const Mat2& sqrt_information, ObservationFrame frame);

  int residual_dim() const override { return 2; }
  int num_variables() const override { return 2; }
  cost::VariableKind variable_kind(int k) const override {
    return k == 0 ? cost::VariableKind::Pose2 : cost::VariableKind::Point2;
  }
  bool evaluate(const double* const* values, const manifold::ChartKind* charts, double* residual,
                double* const* jacobians) const override;

  Vec2 predict(const Vec3& x, const Vec2& f) const;
  Vec2 inverse(const Vec3& x, const Vec2& z) const;

 private:
  Vec2 z_;
  Mat2 S_;
  ObservationFrame frame_;
};

}  // namespace slamlens::models::planar
