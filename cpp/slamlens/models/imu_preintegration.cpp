#include "slamlens/models/imu_preintegration.hpp"

#include <cmath>
#include <stdexcept>

#include "slamlens/lie/so3.hpp"

namespace slamlens::models {

ImuPreintegration::ImuPreintegration(const ImuNoise& noise, const Vec3& bias_gyro, const Vec3& bias_accel,
                                     const Vec3& gravity, std::size_t capacity)
    : noise_(noise), bias_gyro_(bias_gyro), bias_accel_(bias_accel), gravity_(gravity) {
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
void ImuPreintegration::propagate(const ImuSample& s) {
  const double dt = s.dt, dt2 = dt * dt;
  const Vec3 w = s.gyro - bias_gyro_;
  const Vec3 a = s.accel - bias_accel_;
  const Mat3 dR = so3::exp(w * dt);
  const Mat3 Jr = so3::right_jacobian(w * dt);
  const Mat3 Ra = delta_R_ * so3::hat(a);  // Delta R_k [a]x

  // Covariance: Sigma <- A Sigma A^T + B diag(sigma_g^2 / dt, sigma_a^2 / dt) B^T, order (dtheta, dv, dp).
  Mat9 A = Mat9::Identity();
  A.block<3, 3>(0, 0) = dR.transpose();
  A.block<3, 3>(3, 0) = -Ra * dt;
  A.block<3, 3>(6, 0) = -0.5 * Ra * dt2;
  A.block<3, 3>(6, 3) = Mat3::Identity() * dt;
  Eigen::Matrix<double, 9, 6> B = Eigen::Matrix<double, 9, 6>::Zero();
  B.block<3, 3>(0, 0) = Jr * dt;
  B.block<3, 3>(3, 3) = delta_R_ * dt;
  B.block<3, 3>(6, 3) = 0.5 * delta_R_ * dt2;
  Vec6 q;
  q << Vec3::Constant(noise_.gyro_noise_density * noise_.gyro_noise_density / dt),
      Vec3::Constant(noise_.accel_noise_density * noise_.accel_noise_density / dt);
  covariance_ = A * covariance_ * A.transpose() + B * q.asDiagonal() * B.transpose();

  // Bias Jacobians (Forster Appendix B).
  d_p_d_ba_ += d_v_d_ba_ * dt - 0.5 * delta_R_ * dt2;
  d_p_d_bg_ += d_v_d_bg_ * dt - 0.5 * Ra * d_R_d_bg_ * dt2;
  d_v_d_ba_ -= delta_R_ * dt;
  d_v_d_bg_ -= Ra * d_R_d_bg_ * dt;
  d_R_d_bg_ = dR.transpose() * d_R_d_bg_ - Jr * dt;

  // Deltas.
  delta_p_ += delta_v_ * dt + 0.5 * delta_R_ * a * dt2;
  delta_v_ += delta_R_ * a * dt;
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
