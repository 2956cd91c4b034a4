#pragma once
// The preintegrated IMU residual between (NavState_i, Bias_i, NavState_j, Bias_j), 15-dimensional:
//     r = [ eta(x_j, x_{j|i}) ; b_j - b_i ]
// where x_{j|i} = ImuPreintegration::predict(x_i, b_i) (P2 eq. 8, Forster eq. 38 with first-order bias
// correction) and eta is the error of the chosen convention (P2 eq. 12 / 52):
//     Traditional:     eta = (Log(R_j R_{j|i}^T), v_j - v_{j|i}, p_j - p_{j|i})        (P2 eq. 35)
//     RightInvariant:  eta = log(X_j X_{j|i}^{-1}) on SE_2(3)                          (P2 eq. 50)
//     Body:            eta = (Log(R_{j|i}^T R_j), R_i^T (v_j - v_{j|i}), R_i^T (p_j - p_{j|i}))
//                      Forster et al. 2017 eq. 45; GTSAM's ImuFactor states the v, p rows in R_{j|i}
//                      instead of R_i (NavState::localCoordinates), equally invariant
// The last 6 rows are the bias random walk (its own weight, uncorrelated with the first 9).
//
// Jacobians follow P2 eq. 12: d r / d x_j = A_j, d r / d x_i = A_{j|i} Phi(t_j, t_i) with Phi the derivative of
// the prediction. Exact mode uses A_j = J_l^{-1}(eta), A_{j|i} = -J_r^{-1}(eta) of the convention's group
// (SO(3) for the rotation of the traditional error, SE_2(3) for the right-invariant one; P2 eqs. 37, 53);
// IdentityApproximation uses A_j = I, A_{j|i} = -I (P2 eq. 25, what RI-FLS uses). Both are then converted to
// the chart each NavState variable actually uses (charts[0], charts[2]); biases are additive.
//
// Traditional and RightInvariant are world-frame errors: under a change of world frame (yaw about gravity,
// translation, P2 eq. 28) they are equivariant, not invariant, so with the exact Jacobians J N = O(residual);
// with the identity approximation and the right-invariant chart J N = 0 at any point. The Body error is invariant
// (both states' rotations enter as R_i^T, R_{j|i}^T R_j), so J N = 0 at any point with either Jacobian mode: what
// first-estimate Jacobians need, as they evaluate residuals where they are not zero (tests/test_vio_nullspace.py
// measures all three).
//
// Weight: Sigma = A Sigma_pred A^T with A ~ -I (P2 eq. 12), where Sigma_pred is the preintegration covariance
// mapped into the convention's error of x_{j|i}. For the world-frame errors that mapping depends on the state, so
// the weight is frozen at a reference estimate of x_i given at construction (refresh with reweight()); evaluate()
// treats it as constant. The Body error is the preintegration's own coordinates: its weight is Sigma_pim^{-1}.
#include "slamlens/cost/residual_block.hpp"
#include "slamlens/models/imu_preintegration.hpp"

namespace slamlens::models {

enum class ImuErrorConvention { Traditional, RightInvariant, Body };
enum class ImuJacobianMode { Exact, IdentityApproximation };

// "traditional", "right_invariant", "body"
ImuErrorConvention parse_imu_error_convention(const std::string& name);
ImuJacobianMode parse_imu_jacobian_mode(const std::string& name);        // "exact", "identity"

class ImuResidual final : public cost::ResidualBlock {
 public:
  static constexpr int kDim = 15;

  ImuResidual(const models::ImuPreintegration& preintegration, ImuErrorConvention convention,
              ImuJacobianMode jacobian_mode, const manifold::NavState& reference_x_i);

  int residual_dim() const override { return kDim; }
  int num_variables() const override { return 4; }
  cost::VariableKind variable_kind(int k) const override {
    return (k % 2 == 0) ? cost::VariableKind::NavState : cost::VariableKind::Bias;
  }

  bool evaluate(const double* const* values, const manifold::ChartKind* charts, double* residual,
                double* const* jacobians) const override;

  // Recompute the frozen weight at a new estimate of x_i.
  void reweight(const manifold::NavState& reference_x_i);
  // Re-integrate the samples when the bias estimate (storage b_g, b_a) moved far from the linearization point;
  // returns whether it did (the weight is refreshed too).
  bool reintegrate_if_far(const double* bias, double gyro_threshold, double accel_threshold);

  const models::ImuPreintegration& preintegration() const { return preintegration_; }
  ImuErrorConvention convention() const { return convention_; }
  ImuJacobianMode jacobian_mode() const { return jacobian_mode_; }
  // Square-root information of the 9 navigation rows (lower part of L with L^T L = Sigma^{-1}).
  const Mat9& sqrt_information_nav() const { return sqrt_info_nav_; }
  const Vec6& sqrt_information_bias() const { return sqrt_info_bias_; }

 private:
  manifold::ChartKind error_chart() const;
  // The Body convention's rows and Jacobians (evaluate() without the bias rows).
  void evaluate_body(const double* const* values, const manifold::ChartKind* charts, double* residual,
                     double* const* jacobians) const;

  models::ImuPreintegration preintegration_;
  ImuErrorConvention convention_;
  ImuJacobianMode jacobian_mode_;
  manifold::NavState reference_x_i_;
  Mat9 sqrt_info_nav_;
  Vec6 sqrt_info_bias_;
};

}  // namespace slamlens::models
