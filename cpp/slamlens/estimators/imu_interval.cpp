#include "slamlens/estimators/imu_interval.hpp"

#include <stdexcept>
#include <string>

namespace slamlens::estimators {

namespace {

TimedImuSample interpolate(const TimedImuSample& a, const TimedImuSample& b, double t) {
  if (b.t <= a.t) return b;
  const double s = (t - a.t) / (b.t - a.t);
  return {t, (1.0 - s) * a.gyro + s * b.gyro, (1.0 - s) * a.accel + s * b.accel};
}

}  // namespace

void integrate_interval(models::ImuPreintegration& pim, const TimedImuSample& previous,
                        const std::vector<TimedImuSample>& samples, double t0, double t1) {
  if (!(t1 > t0)) throw std::invalid_argument("IMU interval: frame times must increase");
  // `left` is the signal at the integration cursor. Before the first sample of a stream there is nothing to
  // interpolate from, so the first sample's value is held back to t0.
  TimedImuSample left = previous;
  if (!samples.empty() && left.t < t0) left = interpolate(left, samples.front(), t0);
  left.t = t0;
  for (const TimedImuSample& s : samples) {
    if (!(s.t > left.t) && s.t != t0) {
      throw std::invalid_argument("IMU interval: sample times must increase (t = " + std::to_string(s.t) + ")");
    }
    const TimedImuSample end = s.t > t1 ? interpolate(left, s, t1) : s;
    const double dt = end.t - left.t;
    if (dt > 0.0) pim.integrate(dt, 0.5 * (left.gyro + end.gyro), 0.5 * (left.accel + end.accel));
    left = end;
    if (left.t >= t1) return;
  }
  // The last sample is before t1: hold it to t1.
  if (left.t < t1) pim.integrate(t1 - left.t, left.gyro, left.accel);
}

}  // namespace slamlens::estimators
