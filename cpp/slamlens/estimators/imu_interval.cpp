#include "slamlens/estimators/imu_interval.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace slamlens::estimators {

namespace {

TimedImuSample interpolate(const TimedImuSample& a, const TimedImuSample& b, double t) {
  if (b.t <= a.t) return b;
  const double s = (t - a.t) / (b.t - a.t);
  return {t, (1.0 - s) * a.gyro + s * b.gyro, (1.0 - s) * a.accel + s * b.accel};
}

// Calls segment(left, end) for each stretch of the signal between consecutive points covering [t0, t1]: the
// samples, the ends interpolated, and the last sample held to t1 when the samples stop before it.
template <class Segment>
void for_each_segment(const TimedImuSample& previous, const std::vector<TimedImuSample>& samples, double t0,
                      double t1, Segment&& segment) {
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
    if (end.t > left.t) segment(left, end);
    left = end;
    if (left.t >= t1) return;
  }
  if (left.t < t1) segment(left, TimedImuSample{t1, left.gyro, left.accel});
}

}  // namespace

double integrate_interval(models::ImuPreintegration& pim, const TimedImuSample& previous,
                          const std::vector<TimedImuSample>& samples, double t0, double t1) {
  if (!(t1 > t0)) throw std::invalid_argument("IMU interval: frame times must increase");
  int segments = 0;
  for_each_segment(previous, samples, t0, t1, [&](const TimedImuSample&, const TimedImuSample&) { ++segments; });
  // The longest stretch without a sample, counted from the last real sample (before t0 in a gap that spans
  // several frames), not from the interpolated interval ends.
  double last = std::min(previous.t, t0), longest = 0.0;
  for (const TimedImuSample& s : samples) {
    if (s.t > t1) break;
    longest = std::max(longest, s.t - last);
    last = s.t;
  }
  longest = std::max(longest, t1 - last);
  // Each piece adds noise of rank 6 to the 9x9 covariance of (dtheta, dv, dp); the position's own noise comes
  // from the velocity noise of earlier pieces, so an interval integrated in one piece has a singular covariance.
  // Long segments are split so the covariance grows with the time they span as the continuous-time one does.
  const int min_pieces = (kMinImuSteps + segments - 1) / segments;
  for_each_segment(previous, samples, t0, t1, [&](const TimedImuSample& a, const TimedImuSample& b) {
    const double dt = b.t - a.t;
    const int pieces = std::max(min_pieces, static_cast<int>(std::ceil(dt / kMaxImuStep - 1e-9)));
    if (pieces == 1) {
      pim.integrate(dt, 0.5 * (a.gyro + b.gyro), 0.5 * (a.accel + b.accel));
      return;
    }
    for (int k = 0; k < pieces; ++k) {
      const TimedImuSample lo = interpolate(a, b, a.t + dt * k / pieces);
      const TimedImuSample hi = interpolate(a, b, a.t + dt * (k + 1) / pieces);
      pim.integrate(dt / pieces, 0.5 * (lo.gyro + hi.gyro), 0.5 * (lo.accel + hi.accel));
    }
  });
  return longest;
}

}  // namespace slamlens::estimators
