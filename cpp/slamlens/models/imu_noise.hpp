#pragma once
// Continuous-time IMU noise densities, in the units of EuRoC's imu0/sensor.yaml and of P2 Table 1:
//   gyro white noise sigma_g [rad/s/sqrt(Hz)], accel white noise sigma_a [m/s^2/sqrt(Hz)],
//   gyro bias random walk sigma_bg [rad/s^2/sqrt(Hz)], accel bias random walk sigma_ba [m/s^3/sqrt(Hz)].
// Discretized over a step dt as P2 Table 1 does (f = 1/dt): white noise variance sigma^2 / dt, bias random-walk
// variance sigma_b^2 dt.
#include <cmath>
#include <stdexcept>

namespace slamlens::models {

struct ImuNoise {
  double gyro_noise_density = 0.0;
  double accel_noise_density = 0.0;
  double gyro_random_walk = 0.0;
  double accel_random_walk = 0.0;

  void validate() const {
    const double values[] = {gyro_noise_density, accel_noise_density, gyro_random_walk, accel_random_walk};
    for (const double v : values) {
      if (!(v >= 0.0) || !std::isfinite(v)) {
        throw std::invalid_argument("ImuNoise: noise densities must be finite and >= 0");
      }
    }
  }
};

}  // namespace slamlens::models
