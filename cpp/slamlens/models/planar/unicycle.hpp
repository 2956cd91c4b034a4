#pragma once
// P1 App. C2: planar unicycle dynamics between Pose2 states x_t = (x, y, theta) and x_{t+1},
//     x' = x + v dt cos(theta),  y' = y + v dt sin(theta),  theta' = theta + omega dt   (=: g(x_t), Euler step),
// residual r = S (x_{t+1} [-] g(x_t)), S the square-root information of Sigma_w (P1 eq. 3, dynamics term).
#include <Eigen/Core>

#include "slamlens/cost/residual_block.hpp"
#include "slamlens/lie/types.hpp"

namespace slamlens::models::planar {

class UnicycleResidual final : public cost::ResidualBlock {
 public:
  UnicycleResidual(double v, double omega, double dt, const Mat3& sqrt_information);

  int residual_dim() const override { return 3; }
  int num_variables() const override { return 2; }
  cost::VariableKind variable_kind(int) const override { return cost::VariableKind::Pose2; }
  bool evaluate(const double* const* values, const manifold::ChartKind* charts, double* residual,
                double* const* jacobians) const override;

  // g(x) and G = dg/dx, for filters that propagate with the same model.
  Vec3 predict(const Vec3& x) const;
  Mat3 predict_jacobian(const Vec3& x) const;

 private:
  double v_, omega_, dt_;
  Mat3 S_;
};

}  // namespace slamlens::models::planar
