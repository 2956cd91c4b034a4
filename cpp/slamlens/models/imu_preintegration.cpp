#include "slamlens/models/imu_preintegration.hpp"

#include <cmath>
#include <stdexcept>

#include "slamlens/lie/so3.hpp"

namespace slamlens::models {

ImuIntegration parse_imu_integration(const std::string& name) {
  if (name == "euler") return ImuIntegration::euler;
  if (name == "midpoint") return ImuIntegration::midpoint_attitude;
  throw std::invalid_argument("imu_integration: expected 'euler' or 'midpoint', got '" + name + "'");
}

ImuPreintegration::ImuPreintegration(const ImuNoise& noise, const Vec3& bias_gyro, const Vec3& bias_accel,
                                     const Vec3& gravity, std::size_t capacity, ImuIntegration scheme)
    : noise_(noise), scheme_(scheme), bias_gyro_(bias_gyro), bias_accel_(bias_accel), gravity_(gravity) {
  noise_.validate();
  if (!bias_gyro.allFinite() || !bias_accel.allFinite() || !gravity.allFinite()) {
    throw std::invalid_argument("ImuPreintegration: biases and gravity must be finite");
  }
  samples_.reserve(capacity);
  reset();
}

void ImuPreintegration::reset() {
  delta_R_.setIdentity();
  delta_v_.setZero();
  delta_p_.setZero();
  delta_t_ = 0.0;
  covariance_.setZero();
  d_R_d_bg_.setZero();
  d_v_d_bg_.setZero();
  d_v_d_ba_.setZero();
  d_p_d_bg_.setZero();
  d_p_d_ba_.setZero();
}

void ImuPreintegration::integrate(double dt, const Vec3& gyro, const Vec3& accel) {
  if (!(dt > 0.0) || !std::isfinite(dt)) throw std::invalid_argument("ImuPreintegration::integrate: dt must be > 0");
  if (!gyro.allFinite() || !accel.allFinite()) {
    throw std::invalid_argument("ImuPreintegration::integrate: gyro and accel must be finite");
  }
  samples_.push_back({dt, gyro, accel});
  propagate(samples_.back());
}

// One step of Forster eq. (35) (deltas), (62)-(63) (covariance) and Appendix B (bias Jacobians); every update
// uses the values at step k, so Delta p and Delta v are updated before Delta R.
//
// The specific force of the step is applied at the attitude Delta R_k M, with M = Exp(w dt / 2) for
// ImuIntegration::midpoint_attitude (the mid-step attitude: the velocity error per step drops from
// dt^2/2 |w x a| to O(dt^3)) and M = I for ImuIntegration::euler (Forster's and GTSAM's step). With the force
// f = Delta R_k M a in frame i the step is Delta v += f dt, Delta p += Delta v_k dt + f dt^2 / 2; its
// linearization (Forster's convention, measured = true Exp(dtheta)):
//   df/d dtheta_k = -Delta R_k [M a]x = -[f]x Delta R_k,  df/d accel = Delta R_k M,
//   df/d gyro = -C dt / 2 with C = Delta R_k M [a]x J_r(w dt / 2)  (M's dependence on the gyro reading; 0 for euler),
// and the same with the opposite sign for the biases.
void ImuPreintegration::propagate(const ImuSample& s) {
  const double dt = s.dt, dt2 = dt * dt;
  const Vec3 w = s.gyro - bias_gyro_;
  const Vec3 a = s.accel - bias_accel_;
  const Mat3 dR = so3::exp(w * dt);
  const Mat3 Jr = so3::right_jacobian(w * dt);
  const bool midpoint = scheme_ == ImuIntegration::midpoint_attitude;
  const Mat3 R_m = midpoint ? Mat3(delta_R_ * so3::exp(0.5 * w * dt)) : delta_R_;  // attitude of the force
  const Vec3 f = R_m * a;                                                          // force in frame i
  const Mat3 Ra = so3::hat(f) * delta_R_;  // Delta R_k [M a]x
  const Mat3 C = midpoint ? Mat3(R_m * so3::hat(a) * so3::right_jacobian(0.5 * w * dt)) : Mat3::Zero();

  // Covariance: Sigma <- A Sigma A^T + B diag(sigma_g^2 / dt, sigma_a^2 / dt) B^T, order (dtheta, dv, dp).
  Mat9 A = Mat9::Identity();
  A.block<3, 3>(0, 0) = dR.transpose();
  A.block<3, 3>(3, 0) = -Ra * dt;
  A.block<3, 3>(6, 0) = -0.5 * Ra * dt2;
  A.block<3, 3>(6, 3) = Mat3::Identity() * dt;
  Eigen::Matrix<double, 9, 6> B = Eigen::Matrix<double, 9, 6>::Zero();
  B.block<3, 3>(0, 0) = Jr * dt;
  B.block<3, 3>(3, 0) = -0.5 * C * dt2;
  B.block<3, 3>(6, 0) = -0.25 * C * dt2 * dt;
  B.block<3, 3>(3, 3) = R_m * dt;
  B.block<3, 3>(6, 3) = 0.5 * R_m * dt2;
  Vec6 q;
  q << Vec3::Constant(noise_.gyro_noise_density * noise_.gyro_noise_density / dt),
      Vec3::Constant(noise_.accel_noise_density * noise_.accel_noise_density / dt);
  covariance_ = A * covariance_ * A.transpose() + B * q.asDiagonal() * B.transpose();

  // Bias Jacobians (Forster Appendix B, with the mid-step attitude's own gyro-bias term C).
  const Mat3 df_dbg = -Ra * d_R_d_bg_ + 0.5 * C * dt;
  d_p_d_ba_ += d_v_d_ba_ * dt - 0.5 * R_m * dt2;
  d_p_d_bg_ += d_v_d_bg_ * dt + 0.5 * df_dbg * dt2;
  d_v_d_ba_ -= R_m * dt;
  d_v_d_bg_ += df_dbg * dt;
  d_R_d_bg_ = dR.transpose() * d_R_d_bg_ - Jr * dt;

  // Deltas.
  delta_p_ += delta_v_ * dt + 0.5 * f * dt2;
  delta_v_ += f * dt;
  delta_R_ = so3::normalized(delta_R_ * dR);
  delta_t_ += dt;
}

void ImuPreintegration::reintegrate(const Vec3& bias_gyro, const Vec3& bias_accel) {
  bias_gyro_ = bias_gyro;
  bias_accel_ = bias_accel;
  reset();
  for (const ImuSample& s : samples_) propagate(s);
}

bool ImuPreintegration::reintegrate_if_far(const Vec3& bias_gyro, const Vec3& bias_accel, double gyro_threshold,
                                           double accel_threshold) {
  if ((bias_gyro - bias_gyro_).norm() <= gyro_threshold && (bias_accel - bias_accel_).norm() <= accel_threshold) {
    return false;
  }
  reintegrate(bias_gyro, bias_accel);
  return true;
}

Mat6 ImuPreintegration::bias_random_walk_covariance() const {
  Vec6 d;
  d << Vec3::Constant(noise_.gyro_random_walk * noise_.gyro_random_walk * delta_t_),
      Vec3::Constant(noise_.accel_random_walk * noise_.accel_random_walk * delta_t_);
  return d.asDiagonal();
}

Mat3 ImuPreintegration::corrected_delta_R(const Vec3& bias_gyro) const {
  return delta_R_ * so3::exp(d_R_d_bg_ * (bias_gyro - bias_gyro_));
}

Vec3 ImuPreintegration::corrected_delta_v(const Vec3& bias_gyro, const Vec3& bias_accel) const {
  return delta_v_ + d_v_d_bg_ * (bias_gyro - bias_gyro_) + d_v_d_ba_ * (bias_accel - bias_accel_);
}

Vec3 ImuPreintegration::corrected_delta_p(const Vec3& bias_gyro, const Vec3& bias_accel) const {
  return delta_p_ + d_p_d_bg_ * (bias_gyro - bias_gyro_) + d_p_d_ba_ * (bias_accel - bias_accel_);
}

manifold::NavState ImuPreintegration::predict(const manifold::NavState& x_i, const Vec3& bias_gyro,
                                              const Vec3& bias_accel) const {
  const double dt = delta_t_;
  manifold::NavState x;
  x.R = x_i.R * corrected_delta_R(bias_gyro);
  x.v = x_i.v + gravity_ * dt + x_i.R * corrected_delta_v(bias_gyro, bias_accel);
  x.p = x_i.p + x_i.v * dt + 0.5 * gravity_ * dt * dt + x_i.R * corrected_delta_p(bias_gyro, bias_accel);
  return x;
}

}  // namespace slamlens::models
