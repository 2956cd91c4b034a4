#pragma once
// On-manifold IMU preintegration (Forster, Carlone, Dellaert, Scaramuzza, T-RO 2017; P1 Appendix D.3).
//
// Between two keyframes i and j the raw samples (dt_k, gyro_k, accel_k) are folded, with the biases held at
// their linearization point (bg_bar, ba_bar), into
//     Delta R = prod_k Exp((gyro_k - bg_bar) dt_k)                                   (Forster eq. 35)
//     Delta v = sum_k Delta R_k M_k (accel_k - ba_bar) dt_k
//     Delta p = sum_k Delta v_k dt_k + 1/2 Delta R_k M_k (accel_k - ba_bar) dt_k^2
// where M_k = I in Forster's (and GTSAM's) step (ImuIntegration::euler) and M_k = Exp((gyro_k - bg_bar) dt_k / 2)
// with the mid-step attitude (ImuIntegration::midpoint_attitude, the default): Forster's step applies the force
// at the attitude of the step's start, a velocity error of dt^2/2 |w x a| per step that does not average out
// (on P2's 300 s torus, 10 steps of 0.01 s per frame: about the accelerometer noise of a frame, every frame),
// with the 9x9 covariance of (dtheta, dv, dp) propagated sample by sample (Forster eq. 62-63, noise in the frame
// of keyframe i; the rotation noise is Delta R_true = Delta R Exp(-dtheta)) from the continuous densities of
// ImuNoise, and the first-order bias Jacobians of Forster Appendix B (eq. 69-70) so that a moved bias estimate
// b is applied as Delta R(b) = Delta R Exp(dR/dbg (bg - bg_bar)), Delta v(b) = Delta v + dv/dbg dbg + dv/dba dba.
// When b moves far from the linearization point, reintegrate() re-runs the stored samples at the new one.
//
// Samples are kept in a buffer reserved at construction (capacity), so integrate() allocates nothing until the
// capacity is exceeded; all arithmetic is fixed-size Eigen.
#include <cstddef>
#include <string>
#include <vector>

#include "slamlens/lie/types.hpp"
#include "slamlens/manifold/nav_state.hpp"
#include "slamlens/models/imu_noise.hpp"

namespace slamlens::models {

// Where each step applies the specific force: at the attitude of its start (Forster, GTSAM) or mid-step.
enum class ImuIntegration { euler, midpoint_attitude };
ImuIntegration parse_imu_integration(const std::string& name);  // "euler", "midpoint"

struct ImuSample {
  double dt = 0.0;
  Vec3 gyro = Vec3::Zero();
  Vec3 accel = Vec3::Zero();
};

class ImuPreintegration {
 public:
  static Vec3 default_gravity() { return Vec3(0.0, 0.0, -9.81); }

  ImuPreintegration(const ImuNoise& noise, const Vec3& bias_gyro, const Vec3& bias_accel,
                    const Vec3& gravity = default_gravity(), std::size_t capacity = 512,
                    ImuIntegration scheme = ImuIntegration::midpoint_attitude);

  // One raw sample held for dt seconds (dt > 0).
  void integrate(double dt, const Vec3& gyro, const Vec3& accel);

  // Re-run all stored samples with a new bias linearization point.
  void reintegrate(const Vec3& bias_gyro, const Vec3& bias_accel);
  // Re-integrates when |bg - bg_bar| > gyro_threshold or |ba - ba_bar| > accel_threshold; returns whether it did.
  bool reintegrate_if_far(const Vec3& bias_gyro, const Vec3& bias_accel, double gyro_threshold,
                          double accel_threshold);

  // The deltas at the linearization point.
  const Mat3& delta_R() const { return delta_R_; }
  const Vec3& delta_v() const { return delta_v_; }
  const Vec3& delta_p() const { return delta_p_; }
  double delta_t() const { return delta_t_; }
  // Covariance of (dtheta, dv, dp) in the frame of keyframe i.
  const Mat9& covariance() const { return covariance_; }
  // Covariance of the bias random walk over delta_t: diag(sigma_bg^2 dt, sigma_ba^2 dt) (P2 Table 1).
  Mat6 bias_random_walk_covariance() const;

  const Mat3& d_R_d_bg() const { return d_R_d_bg_; }
  const Mat3& d_v_d_bg() const { return d_v_d_bg_; }
  const Mat3& d_v_d_ba() const { return d_v_d_ba_; }
  const Mat3& d_p_d_bg() const { return d_p_d_bg_; }
  const Mat3& d_p_d_ba() const { return d_p_d_ba_; }

  const Vec3& bias_gyro() const { return bias_gyro_; }
  const Vec3& bias_accel() const { return bias_accel_; }
  const Vec3& gravity() const { return gravity_; }
  const ImuNoise& noise() const { return noise_; }
  ImuIntegration scheme() const { return scheme_; }
  std::size_t num_samples() const { return samples_.size(); }

  // First-order bias correction (Forster eq. 44) at the bias estimate (bg, ba).
  Mat3 corrected_delta_R(const Vec3& bias_gyro) const;
  Vec3 corrected_delta_v(const Vec3& bias_gyro, const Vec3& bias_accel) const;
  Vec3 corrected_delta_p(const Vec3& bias_gyro, const Vec3& bias_accel) const;

  // x_{j|i}: the state at j predicted from x_i with biases (bg, ba) (Forster eq. 38 / P2 eq. 8):
  //   R_j = R_i Delta R,  v_j = v_i + g dt + R_i Delta v,  p_j = p_i + v_i dt + g dt^2 / 2 + R_i Delta p.
  manifold::NavState predict(const manifold::NavState& x_i, const Vec3& bias_gyro, const Vec3& bias_accel) const;

 private:
  void reset();
  void propagate(const ImuSample& s);

  ImuNoise noise_;
  ImuIntegration scheme_;
  Vec3 bias_gyro_, bias_accel_, gravity_;
  std::vector<ImuSample> samples_;

  Mat3 delta_R_;
  Vec3 delta_v_, delta_p_;
  double delta_t_ = 0.0;
  Mat9 covariance_;
  Mat3 d_R_d_bg_, d_v_d_bg_, d_v_d_ba_, d_p_d_bg_, d_p_d_ba_;
};

}  // namespace slamlens::models
