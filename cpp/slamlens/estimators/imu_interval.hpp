#pragma once
// Feeding the raw IMU samples between two frames into a preintegration.
//
// The samples are points of a signal (t_s, omega_s, a_s); between consecutive samples we integrate the midpoint
// value (the trapezoid rule, second-order accurate), and the ends of [t0, t1] that fall between samples are
// linearly interpolated. The last sample of one interval is kept to start the next.
#include <vector>

#include "slamlens/models/imu_preintegration.hpp"

namespace slamlens::estimators {

struct TimedImuSample {
  double t = 0.0;
  Vec3 gyro = Vec3::Zero();
  Vec3 accel = Vec3::Zero();
};

// Integrates the signal over [t0, t1] given `previous` (the last sample at or before t0, or t > t0 when none
// exists yet) and `samples` (t0 < t <= t1, increasing). Throws std::invalid_argument on non-increasing times or
// when nothing covers the interval.
void integrate_interval(models::ImuPreintegration& pim, const TimedImuSample& previous,
                        const std::vector<TimedImuSample>& samples, double t0, double t1);

}  // namespace slamlens::estimators
