// Re-preintegration of IMU intervals whose bias estimate moved (settings.reintegrate_gyro / reintegrate_accel).
//
// propagate preintegrates each interval once, at the bias estimate of its first state at that time; the IMU
// residual then applies a moved bias b = b_bar + db to first order through the bias Jacobians (Forster eq. 44).
// The neglected terms are second order in db: for an interval dt with angular rate w and specific force a,
// roughly |w| dt (|db_g| dt)^2 in rotation, |a| |db_g|^2 dt^3 / 6 and |db_g| |db_a| dt^2 / 2 in velocity.
// When |db_g| or |db_a| exceeds its threshold the interval is re-run from its raw samples (kept in the
// residual's ImuPreintegration) at the current estimate and the weight refreshed (ImuResidual::reintegrate_if_far).
// Thresholds: the defaults of reintegrate_gyro and reintegrate_accel (settings_schema.cpp), measured by
// benchmarks/bias_correction_error.py.
#include <limits>

#include "slamlens/estimators/running_cost.hpp"
#include "slamlens/models/imu_residual.hpp"

namespace slamlens::estimators {

int RunningCost::reintegrate_moved_intervals() {
  if (!(settings_.reintegrate_gyro > 0.0) && !(settings_.reintegrate_accel > 0.0)) return 0;
  constexpr double kNever = std::numeric_limits<double>::infinity();
  const double gyro = settings_.reintegrate_gyro > 0.0 ? settings_.reintegrate_gyro : kNever;
  const double accel = settings_.reintegrate_accel > 0.0 ? settings_.reintegrate_accel : kNever;
  int count = 0;
  for (auto it = imu_residuals_.begin(); it != imu_residuals_.end();) {
    if (!problem_.has_residual(it->second)) {  // marginalized (now part of a prior): its linearization is final
      it = imu_residuals_.erase(it);
      continue;
    }
    const cost::Residual& r = problem_.residual(it->second);
    // The engine owns the block; changing its preintegration changes the residual's values, not its structure.
    auto* imu = dynamic_cast<models::ImuResidual*>(r.block.get());
    if (imu != nullptr && imu->reintegrate_if_far(problem_.variable(r.variables[1]).value.data(), gyro, accel)) {
      if (settings_.incremental_batch()) incremental_.mark_changed(it->second);
      ++count;
    }
    ++it;
  }
  reintegrations_ += count;
  return count;
}

}  // namespace slamlens::estimators
