#include "slamlens/models/imu_residual.hpp"

#include <Eigen/Cholesky>
#include <stdexcept>
#include <string>

#include "slamlens/models/chart_jacobians.hpp"
#include "slamlens/cost/storage.hpp"

namespace slamlens::models {

using Mat96 = Eigen::Matrix<double, 9, 6>;

ImuErrorConvention parse_imu_error_convention(const std::string& name) {
  if (name == "traditional") return ImuErrorConvention::Traditional;
  if (name == "right_invariant") return ImuErrorConvention::RightInvariant;
  throw std::invalid_argument("unknown IMU error convention '" + name + "': expected 'traditional' or 'right_invariant'");
}

ImuJacobianMode parse_imu_jacobian_mode(const std::string& name) {
  if (name == "exact") return ImuJacobianMode::Exact;
  if (name == "identity") return ImuJacobianMode::IdentityApproximation;
  throw std::invalid_argument("unknown IMU Jacobian mode '" + name + "': expected 'exact' or 'identity'");
}

namespace {

// d x_{j|i} / d x_i in the global chart (Phi of P2 eq. 12 before any chart change): perturbing
// R_i -> Exp(t) R_i, v_i + dv, p_i + dp moves R_{j|i} by Exp(t), v_{j|i} by dv - (R_i Dv)^ t and
// p_{j|i} by dp + dv dt - (R_i Dp)^ t.
Mat9 prediction_jacobian_state(const manifold::NavState& x_i, const Vec3& dv, const Vec3& dp, double dt) {
  Mat9 Phi = Mat9::Identity();
  Phi.block<3, 3>(3, 0) = -so3::hat(x_i.R * dv);
  Phi.block<3, 3>(6, 0) = -so3::hat(x_i.R * dp);
  Phi.block<3, 3>(6, 3) = Mat3::Identity() * dt;
  return Phi;
}

// d x_{j|i} / d (b_g, b_a) in the global chart, through the first-order bias correction (Forster eq. 44):
// R_i Delta R Exp(J_bg dbg + J_bg e) = Exp(R_{j|i} J_r(J_bg dbg) J_bg e) R_{j|i}.
Mat96 prediction_jacobian_bias(const models::ImuPreintegration& pim, const manifold::NavState& x_i,
                               const manifold::NavState& pred, const Vec3& bg) {
  Mat96 B = Mat96::Zero();
  const Vec3 phi = pim.d_R_d_bg() * (bg - pim.bias_gyro());
  B.block<3, 3>(0, 0) = pred.R * so3::right_jacobian(phi) * pim.d_R_d_bg();
  B.block<3, 3>(3, 0) = x_i.R * pim.d_v_d_bg();
  B.block<3, 3>(3, 3) = x_i.R * pim.d_v_d_ba();
  B.block<3, 3>(6, 0) = x_i.R * pim.d_p_d_bg();
  B.block<3, 3>(6, 3) = x_i.R * pim.d_p_d_ba();
  return B;
}

}  // namespace

ImuResidual::ImuResidual(const models::ImuPreintegration& preintegration, ImuErrorConvention convention,
                         ImuJacobianMode jacobian_mode, const manifold::NavState& reference_x_i)
    : preintegration_(preintegration), convention_(convention), jacobian_mode_(jacobian_mode) {
  if (preintegration_.num_samples() == 0) throw std::invalid_argument("ImuResidual: the preintegration holds no samples");
  reweight(reference_x_i);
}

manifold::ChartKind ImuResidual::error_chart() const {
  return convention_ == ImuErrorConvention::RightInvariant ? manifold::ChartKind::RightInvariant
                                                           : manifold::ChartKind::TraditionalGlobal;
}

// Forster's noise enters as Delta R Exp(dtheta), Delta v + dv, Delta p + dp in frame i, i.e. the prediction's
// global-chart error (R_{j|i} dtheta, R_i dv, R_i dp); nav_global_to_chart takes it to the convention's error.
void ImuResidual::reweight(const manifold::NavState& reference_x_i) {
  reference_x_i_ = reference_x_i;
  const auto& pim = preintegration_;
  const manifold::NavState pred = pim.predict(reference_x_i, pim.bias_gyro(), pim.bias_accel());
  Mat9 G = Mat9::Zero();
  G.block<3, 3>(0, 0) = pred.R;
  G.block<3, 3>(3, 3) = reference_x_i.R;
  G.block<3, 3>(6, 6) = reference_x_i.R;
  G = nav_global_to_chart(error_chart(), pred) * G;
  const Mat9 sigma = G * pim.covariance() * G.transpose();
  const Eigen::LLT<Mat9> llt(sigma);
  if (llt.info() != Eigen::Success) {
    throw std::invalid_argument("ImuResidual: preintegration covariance is not positive definite (zero noise?)");
  }
  sqrt_info_nav_ = llt.matrixL().solve(Mat9::Identity());
  const Vec6 var_b = pim.bias_random_walk_covariance().diagonal();
  if (!(var_b.minCoeff() > 0.0)) {
    throw std::invalid_argument("ImuResidual: bias random walks must be > 0 for the bias residual");
  }
  sqrt_info_bias_ = var_b.cwiseSqrt().cwiseInverse();
}

bool ImuResidual::reintegrate_if_far(const double* bias, double gyro_threshold, double accel_threshold) {
  const Eigen::Map<const Vec6> b(bias);
  if (!preintegration_.reintegrate_if_far(b.head<3>(), b.tail<3>(), gyro_threshold, accel_threshold)) return false;
  reweight(reference_x_i_);
  return true;
}

bool ImuResidual::evaluate(const double* const* values, const manifold::ChartKind* charts, double* residual,
                           double* const* jacobians) const {
  const auto& pim = preintegration_;
  const manifold::NavState x_i = cost::load_nav_state(values[0]);
  const manifold::NavState x_j = cost::load_nav_state(values[2]);
  const Eigen::Map<const Vec6> b_i(values[1]);
  const Eigen::Map<const Vec6> b_j(values[3]);
  const Vec3 bg = b_i.head<3>(), ba = b_i.tail<3>();

  const manifold::NavState pred = pim.predict(x_i, bg, ba);
  const manifold::ChartKind ec = error_chart();
  const Vec9 eta = manifold::NavStateChart{ec}.minus(x_j, pred);

  Eigen::Map<Vec15> r(residual);
  r.head<9>() = sqrt_info_nav_ * eta;
  r.tail<6>() = sqrt_info_bias_.cwiseProduct(b_j - b_i);
  if (jacobians == nullptr) return true;

  // A_j and A_{j|i} of P2 eq. 12 in the convention's coordinates.
  Mat9 A_j = Mat9::Identity(), A_pred = -Mat9::Identity();
  if (jacobian_mode_ == ImuJacobianMode::Exact) {
    if (convention_ == ImuErrorConvention::RightInvariant) {
      A_j = se23::left_jacobian_inv(eta);
      A_pred = -se23::right_jacobian_inv(eta);
    } else {
      A_j.block<3, 3>(0, 0) = so3::left_jacobian_inv(eta.head<3>());
      A_pred.block<3, 3>(0, 0) = -so3::right_jacobian_inv(eta.head<3>());
    }
  }
  const Mat9 W_pred = sqrt_info_nav_ * A_pred * nav_global_to_chart(ec, pred);
  const double dt = pim.delta_t();

  if (jacobians[0] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 15, 9>> J(jacobians[0]);
    J.topRows<9>() = W_pred *
                     prediction_jacobian_state(x_i, pim.corrected_delta_v(bg, ba), pim.corrected_delta_p(bg, ba), dt) *
                     nav_chart_to_global(charts[0], x_i);
    J.bottomRows<6>().setZero();
  }
  if (jacobians[1] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 15, 6>> J(jacobians[1]);
    J.topRows<9>() = W_pred * prediction_jacobian_bias(pim, x_i, pred, bg);
    J.bottomRows<6>() = -Mat6(sqrt_info_bias_.asDiagonal());
  }
  if (jacobians[2] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 15, 9>> J(jacobians[2]);
    J.topRows<9>() = sqrt_info_nav_ * A_j * nav_global_to_chart(ec, x_j) * nav_chart_to_global(charts[2], x_j);
    J.bottomRows<6>().setZero();
  }
  if (jacobians[3] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 15, 6>> J(jacobians[3]);
    J.topRows<9>().setZero();
    J.bottomRows<6>() = Mat6(sqrt_info_bias_.asDiagonal());
  }
  return true;
}

}  // namespace slamlens::models
