// The MSCKF's pose-only clones (P1 Alg. 2 / Alg. 9; settings.clones = pose).
//
// P1's MSCKF full state is one IMU state x_IMU = (pose, velocity, biases) plus n poses (eq. 28). In the running
// cost that is: after frame k's update, when x_{k+1} and the IMU residual (k, k+1) have been added, NavState_k is
// re-expressed as (Pose_k, Velocity_k) (cost/split_nav_state_residual.hpp, exact for the traditional charts) and
// Velocity_k, Bias_k are marginalized. The IMU residual then lives in the prior on (Pose_k, x_{k+1}, older
// clones): the EKF propagation of P1 Thm 5.1 / Alg. 2 lines 24-25, with the clone Pose_k being P1's pose
// augmentation with epsilon -> 0 (line 6). Feature updates then see poses for the clones and the NavState for
// the newest frame.
#include <memory>

#include "slamlens/cost/split_nav_state_residual.hpp"
#include "slamlens/cost/storage.hpp"
#include "slamlens/estimators/running_cost.hpp"

namespace slamlens::estimators {

cost::VariableId RunningCost::body_id(std::int64_t frame) const {
  return problem_.has_variable(nav_id(frame)) ? nav_id(frame) : pose_id(frame);
}

cost::VariableKind RunningCost::body_kind(std::int64_t frame) const { return problem_.variable(body_id(frame)).kind; }

manifold::Pose RunningCost::body_pose(std::int64_t frame) const {
  const cost::Variable& v = problem_.variable(body_id(frame));
  return cost::load_body_pose(v.kind, v.value.data());
}

void RunningCost::make_pose_clone(std::int64_t frame) {
  if (frame < 0 || !problem_.has_variable(nav_id(frame))) return;
  cost::split_nav_state(problem_, nav_id(frame), pose_id(frame), velocity_id(frame));
  solver_.marginalize(problem_, {velocity_id(frame), bias_id(frame)}, marginalization_options());
}

}  // namespace slamlens::estimators
