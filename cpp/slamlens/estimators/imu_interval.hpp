#pragma once
// Feeding the raw IMU samples between two frames into a preintegration.
//
// The samples are points of a signal (t_s, omega_s, a_s); between consecutive samples we integrate the midpoint
// value (the trapezoid rule, second-order accurate), and the ends of [t0, t1] that fall between samples are
// linearly interpolated. The last sample of one interval is kept to start the next. A stretch without samples
// (a gap, an IMU that ends before the frames, an IMU at the camera rate) is integrated in pieces of at most
// kMaxImuStep from the bracketing samples (the last one held when none follows), and every interval in at least
// kMinImuSteps pieces, so its covariance is positive definite and grows with the time it spans.
#include <vector>

#include "slamlens/models/imu_preintegration.hpp"

namespace slamlens::estimators {

struct TimedImuSample {
  double t = 0.0;
  Vec3 gyro = Vec3::Zero();
  Vec3 accel = Vec3::Zero();
};

constexpr double kMaxImuStep = 0.02;  // s: a 50 Hz IMU or faster is integrated sample by sample
constexpr int kMinImuSteps = 3;

// Integrates the signal over [t0, t1] given `previous` (the last sample at or before t0, or t > t0 when none
// exists yet) and `samples` (t0 < t <= t1, increasing); returns the longest time up to t1 without a sample (s),
// counted from `previous` (so a gap spanning several frames grows frame by frame). Throws
// std::invalid_argument on non-increasing times.
double integrate_interval(models::ImuPreintegration& pim, const TimedImuSample& previous,
                        const std::vector<TimedImuSample>& samples, double t0, double t1);

}  // namespace slamlens::estimators
