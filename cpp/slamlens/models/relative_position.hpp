#pragma once
// A 3-D point f_W observed from a Pose T_WB = (R, p) as its position in the body frame (a stand-in for a
// reprojection residual where a simple, well-conditioned point observation is wanted: benchmarks, tests):
//     h(T, f) = R^T (f - p),   r = S (h - z).
// Jacobians w.r.t. the pose tangent (dtheta, dp) for each chart, u = f - p:
//   TraditionalGlobal (R = Exp(dtheta) R0):  [R0^T u^,  -R0^T]
//   TraditionalLocal  (R = R0 Exp(dtheta)):  [h^,       -R0^T]
//   RightInvariant    (T = exp(xi) T0):      [R0^T f^,  -R0^T]
// and R^T w.r.t. f.
#include <Eigen/Core>

#include "slamlens/cost/residual_block.hpp"
#include "slamlens/lie/types.hpp"

namespace slamlens::models {

class RelativePositionResidual final : public cost::ResidualBlock {
 public:
  RelativePositionResidual(const Vec3& z, const Mat3& sqrt_information) : z_(z), S_(sqrt_information) {}

  int residual_dim() const override { return 3; }
  int num_variables() const override { return 2; }
  cost::VariableKind variable_kind(int k) const override {
    return k == 0 ? cost::VariableKind::Pose : cost::VariableKind::Point3;
  }
  bool evaluate(const double* const* values, const manifold::ChartKind* charts, double* residual,
                double* const* jacobians) const override;

 private:
  Vec3 z_;
  Mat3 S_;
};

}  // namespace slamlens::models
