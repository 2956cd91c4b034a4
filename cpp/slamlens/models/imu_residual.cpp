#include "slamlens/models/imu_residual.hpp"

#include <Eigen/Cholesky>
#include <stdexcept>
#include <string>

#include "slamlens/manifold/chart_jacobians.hpp"
#include "slamlens/cost/storage.hpp"

namespace slamlens::models {

using Mat96 = Eigen::Matrix<double, 9, 6>;

ImuErrorConvention parse_imu_error_convention(const std::string& name) {
  if (name == "traditional") return ImuErrorConvention::Traditional;
  if (name == "right_invariant") return ImuErrorConvention::RightInvariant;
  if (name == "body") return ImuErrorConvention::Body;
  throw std::invalid_argument("unknown IMU error convention '" + name +
                              "': expected 'traditional', 'right_invariant' or 'body'");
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
  Mat9 sigma = pim.covariance();
  if (convention_ != ImuErrorConvention::Body) {
    const manifold::NavState pred = pim.predict(reference_x_i, pim.bias_gyro(), pim.bias_accel());
    Mat9 G = Mat9::Zero();
    G.block<3, 3>(0, 0) = pred.R;
    G.block<3, 3>(3, 3) = reference_x_i.R;
    G.block<3, 3>(6, 6) = reference_x_i.R;
    G = manifold::nav_global_to_chart(error_chart(), pred) * G;
    sigma = G * pim.covariance() * G.transpose();
  }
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
  const Eigen::Map<const Vec6> b_i(values[1]);
  const Eigen::Map<const Vec6> b_j(values[3]);
  Eigen::Map<Vec15> r(residual);
  r.tail<6>() = sqrt_info_bias_.cwiseProduct(b_j - b_i);
  if (jacobians != nullptr) {  // the bias random-walk rows, the same in every convention
    for (int k : {0, 2}) {
      if (jacobians[k] != nullptr) Eigen::Map<Eigen::Matrix<double, 15, 9>>(jacobians[k]).bottomRows<6>().setZero();
    }
    if (jacobians[1] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 15, 6>>(jacobians[1]).bottomRows<6>() = -Mat6(sqrt_info_bias_.asDiagonal());
    }
    if (jacobians[3] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 15, 6>> J(jacobians[3]);
      J.topRows<9>().setZero();
      J.bottomRows<6>() = Mat6(sqrt_info_bias_.asDiagonal());
    }
  }
  if (convention_ == ImuErrorConvention::Body) {
    evaluate_body(values, charts, residual, jacobians);
    return true;
  }

  const manifold::NavState x_i = cost::load_nav_state(values[0]);
  const manifold::NavState x_j = cost::load_nav_state(values[2]);
  const Vec3 bg = b_i.head<3>(), ba = b_i.tail<3>();
  const manifold::NavState pred = pim.predict(x_i, bg, ba);
  const manifold::ChartKind ec = error_chart();
  const Vec9 eta = manifold::NavStateChart{ec}.minus(x_j, pred);
  r.head<9>() = sqrt_info_nav_ * eta;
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
  const Mat9 W_pred = sqrt_info_nav_ * A_pred * manifold::nav_global_to_chart(ec, pred);
  const double dt = pim.delta_t();

  if (jacobians[0] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 15, 9>>(jacobians[0]).topRows<9>() =
        W_pred * prediction_jacobian_state(x_i, pim.corrected_delta_v(bg, ba), pim.corrected_delta_p(bg, ba), dt) *
        manifold::nav_chart_to_global(charts[0], x_i);
  }
  if (jacobians[1] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 15, 6>>(jacobians[1]).topRows<9>() =
        W_pred * prediction_jacobian_bias(pim, x_i, pred, bg);
  }
  if (jacobians[2] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 15, 9>>(jacobians[2]).topRows<9>() =
        sqrt_info_nav_ * A_j * manifold::nav_global_to_chart(ec, x_j) * manifold::nav_chart_to_global(charts[2], x_j);
  }
  return true;
}

// Forster's error e = (Log(R_{j|i}^T R_j), R_i^T (v_j - v_{j|i}), R_i^T (p_j - p_{j|i})), where
// v_j - v_{j|i} = v_j - v_i - g dt - R_i Dv(b) and p_j - p_{j|i} = p_j - p_i - v_i dt - g dt^2 / 2 - R_i Dp(b).
// Derivatives w.r.t. the global-chart perturbations R -> Exp(t) R, v + dv, p + dp (then into each variable's
// chart): with M = R_{j|i}^T R_j = Exp(e_R), Exp(t) on R_i or R_j multiplies M by Exp(-+R_j^T t) on the right,
// and R_i^T Exp(-t) w = R_i^T (w + [w]x t); the gyro bias moves R_{j|i} by Exp(J_r(phi) J_bg db) on the right
// (Forster eq. 44), i.e. M by Exp(-J_r(phi) J_bg db) on the left.
void ImuResidual::evaluate_body(const double* const* values, const manifold::ChartKind* charts, double* residual,
                                double* const* jacobians) const {
  const auto& pim = preintegration_;
  const manifold::NavState x_i = cost::load_nav_state(values[0]);
  const manifold::NavState x_j = cost::load_nav_state(values[2]);
  const Eigen::Map<const Vec6> b_i(values[1]);
  const Vec3 bg = b_i.head<3>(), ba = b_i.tail<3>();
  const manifold::NavState pred = pim.predict(x_i, bg, ba);
  const Mat3 Rt_i = x_i.R.transpose();
  Vec9 e;
  e.head<3>() = so3::log(pred.R.transpose() * x_j.R);
  e.segment<3>(3) = Rt_i * (x_j.v - pred.v);
  e.tail<3>() = Rt_i * (x_j.p - pred.p);
  Eigen::Map<Vec15>(residual).head<9>() = sqrt_info_nav_ * e;
  if (jacobians == nullptr) return;

  const bool exact = jacobian_mode_ == ImuJacobianMode::Exact;
  const Mat3 Jr_inv = exact ? so3::right_jacobian_inv(e.head<3>()) : Mat3::Identity();
  const Mat3 Jl_inv = exact ? so3::left_jacobian_inv(e.head<3>()) : Mat3::Identity();
  const double dt = pim.delta_t();
  if (jacobians[0] != nullptr) {
    const Vec3 w = x_j.v - x_i.v - pim.gravity() * dt;
    const Vec3 u = x_j.p - x_i.p - x_i.v * dt - 0.5 * pim.gravity() * dt * dt;
    Mat9 D = Mat9::Zero();
    D.block<3, 3>(0, 0) = -Jr_inv * x_j.R.transpose();
    D.block<3, 3>(3, 0) = Rt_i * so3::hat(w);
    D.block<3, 3>(3, 3) = -Rt_i;
    D.block<3, 3>(6, 0) = Rt_i * so3::hat(u);
    D.block<3, 3>(6, 3) = -Rt_i * dt;
    D.block<3, 3>(6, 6) = -Rt_i;
    Eigen::Map<Eigen::Matrix<double, 15, 9>>(jacobians[0]).topRows<9>() =
        sqrt_info_nav_ * D * manifold::nav_chart_to_global(charts[0], x_i);
  }
  if (jacobians[1] != nullptr) {
    const Vec3 phi = pim.d_R_d_bg() * (bg - pim.bias_gyro());
    Mat96 B = Mat96::Zero();
    B.block<3, 3>(0, 0) = -Jl_inv * so3::right_jacobian(phi) * pim.d_R_d_bg();
    B.block<3, 3>(3, 0) = -pim.d_v_d_bg();
    B.block<3, 3>(3, 3) = -pim.d_v_d_ba();
    B.block<3, 3>(6, 0) = -pim.d_p_d_bg();
    B.block<3, 3>(6, 3) = -pim.d_p_d_ba();
    Eigen::Map<Eigen::Matrix<double, 15, 6>>(jacobians[1]).topRows<9>() = sqrt_info_nav_ * B;
  }
  if (jacobians[2] != nullptr) {
    Mat9 D = Mat9::Zero();
    D.block<3, 3>(0, 0) = Jr_inv * x_j.R.transpose();
    D.block<3, 3>(3, 3) = Rt_i;
    D.block<3, 3>(6, 6) = Rt_i;
    Eigen::Map<Eigen::Matrix<double, 15, 9>>(jacobians[2]).topRows<9>() =
        sqrt_info_nav_ * D * manifold::nav_chart_to_global(charts[2], x_j);
  }
}

}  // namespace slamlens::models
