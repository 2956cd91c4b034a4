#pragma once
// Marginalizing part of a navigation state: re-expressing the residuals on NavState_k (R, v, p) as residuals on
// (Pose_k (R, p), Velocity_k v), so that the velocity (with the bias) can be marginalized while the pose stays --
// the pose-only clones of P1's MSCKF (Alg. 2 / Alg. 9, eq. 28: the full state holds one IMU state and poses).
//
// With the traditional charts (chart_kind.hpp) the NavState chart is a product:
//     (R, v, p) [+] (dtheta, dv, dp) = (R [+] dtheta, v + dv, p + dp) = ((R, p) [+]_Pose (dtheta, dp), v + dv),
// and likewise for [-]. So r(NavState, ...) equals r'(Pose, Velocity, ...) with the NavState composed from the two,
// exactly, and the Jacobians are the NavState's columns permuted:
//     J_Pose = [J_nav(:, dtheta) J_nav(:, dp)],   J_Velocity = J_nav(:, dv).
// With the right-invariant chart X = exp(xi) X_bar on SE_2(3) the (R, p) part is exactly SE(3)'s right-invariant
// pose chart (both exponentials put J_l(xi_theta) xi_p in the translation), but the velocity turns with the
// rotation, v = Exp(xi_theta) v_bar + J_l(xi_theta) xi_v: the Pose keeps the right-invariant chart, the Velocity
// is additive, and the chain rule at the evaluation point (v fixed while the pose turns: xi_v = hat(v) dtheta)
//     J_Pose = [J_nav(:, dtheta) + J_nav(:, dv) hat(v)   J_nav(:, dp)],   J_Velocity = J_nav(:, dv).
// The residuals are still evaluated exactly, so the cost is unchanged; a Gauss-Newton step differs at second
// order (the two parametrizations retract differently). Marginalizing the velocity then leaves the marginal of
// the NavState's (xi_theta, xi_p): pose clones on SE(3) with a right-invariant error, the clones of Yang, Chen
// and Huang's decoupled right-invariant MSCKF (RA-L 2022, "Decoupled Right Invariant Error States for Consistent
// Visual-Inertial Navigation"), whose unobservable directions (yaw, translation) stay constant.
#include <array>
#include <memory>
#include <vector>

#include "slamlens/cost/linear_prior.hpp"
#include "slamlens/cost/problem.hpp"
#include "slamlens/cost/residual_block.hpp"

namespace slamlens::cost {

// A residual block whose NavState variable `index` is presented as two variables, Pose at `index` and Velocity
// at `index + 1` (the others keep their order) -- or as the Pose alone when the block does not use that
// velocity (ResidualBlock::uses_velocity; the NavState's velocity slot is then filled with zeros, which the block
// does not read). Nothing is allocated per evaluation.
class SplitNavStateResidual final : public ResidualBlock {
 public:
  SplitNavStateResidual(std::unique_ptr<ResidualBlock> inner, int index);

  int residual_dim() const override { return inner_->residual_dim(); }
  int num_variables() const override { return inner_->num_variables() + (with_velocity_ ? 1 : 0); }
  bool uses_velocity(int k) const override;
  VariableKind variable_kind(int k) const override;
  bool evaluate(const double* const* values, const manifold::ChartKind* charts, double* residual,
                double* const* jacobians) const override;

  const ResidualBlock& inner() const { return *inner_; }

 private:
  int outer(int inner_k) const { return inner_k <= index_ || !with_velocity_ ? inner_k : inner_k + 1; }

  std::unique_ptr<ResidualBlock> inner_;
  int index_;
  bool with_velocity_;
  mutable std::vector<const double*> values_;
  mutable std::vector<manifold::ChartKind> charts_;
  mutable std::vector<double*> jacobians_;
  mutable std::array<double, 15> nav_{};
  mutable std::vector<double> nav_jacobian_;  // residual_dim x 9, column-major
};

// The same linear prior with NavState variable `index` replaced by (Pose, Velocity): its linearization point
// split, the columns of R (and of the information) permuted; exact for the traditional charts.
std::unique_ptr<LinearPriorResidual> split_linear_prior(const LinearPriorResidual& prior, int index);

// Replaces the NavState variable `nav` of `problem` by Pose `pose` and Velocity `velocity` (same value, chart,
// fixed flag and first estimate): every residual touching it is re-expressed (linear priors by
// split_linear_prior, others through SplitNavStateResidual, on the Pose alone if they do not use the velocity)
// and `nav` is removed. The cost is unchanged, and with the traditional charts every Gauss-Newton step too. A
// right-invariant NavState's linear priors are wrapped in SplitNavStateResidual (x [-] x* is not linear in the
// split charts), exact but no longer LinearPriorResidual: split a state only to marginalize its velocity at once
// (the pose clones), which folds them into a new prior. Returns the new residual ids.
std::vector<ResidualId> split_nav_state(Problem& problem, VariableId nav, VariableId pose, VariableId velocity);

}  // namespace slamlens::cost
