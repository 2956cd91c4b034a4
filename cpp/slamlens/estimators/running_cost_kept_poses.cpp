// Keeping a leaving state's pose while it sees landmarks that stay (settings kept_poses_s).
//
// Marginalizing a state x_a whose views include landmarks a staying state also sees makes its prior dense over
// those landmarks: each is 3 unknowns of the dense reduced system from then on (re-anchored inside the prior, to
// first order, with reanchor_in_prior), or, without reanchor_in_prior, the landmarks end with their next anchor.
// A fixed-lag smoother on world points (GTSAM's) keeps such points in a marginal dense over them, as long as they
// are observed. Here x_a's velocity and biases are marginalized instead (the pose-only clones of
// running_cost_clones.cpp: its IMU residuals fold into a prior over poses and the next state) and its pose stays
// a variable with its views as nonlinear reprojections. Every landmark then has reprojections only and stays a
// 3x3 block of the Schur complement (solve/ordering.hpp); one anchored in x_a keeps its anchor and needs no
// re-anchoring; x_a costs 6 unknowns, not 3 per landmark.
//
// The frames that leave together are closed under "sees a landmark a staying or kept frame also sees": every
// landmark they see leaves with them, so their prior holds poses and states only. A pose is kept at most
// kept_poses_s beyond the horizon (6 unknowns each in the reduced system: a bound in time, so that a 20 Hz stream
// keeps twice the poses of a 10 Hz one over the same track lengths); then it leaves as any state does (its
// landmarks re-anchored, running_cost_reanchor.cpp, or its departure delayed,
// running_cost_delayed_marginalization.cpp). The split is exact for the traditional charts; with the
// right-invariant one the cost is unchanged and a step differs at second order (split_nav_state_residual.hpp).
#include <algorithm>
#include <set>

#include "slamlens/cost/split_nav_state_residual.hpp"
#include "slamlens/estimators/running_cost.hpp"

namespace slamlens::estimators {

bool RunningCost::keeps_poses() const {
  return settings_.kept_poses_s > 0.0 && settings_.reanchors_landmarks() &&
         settings_.marginalize == Marginalize::Oldest && settings_.horizon_s > 0.0 &&
         !settings_.drop_shared_observations;
}

std::set<std::int64_t> RunningCost::kept_poses(const std::vector<std::int64_t>& departures) const {
  std::set<std::int64_t> leaving(departures.begin(), departures.end());
  // Removing a frame from the leaving set can make another landmark shared between leaving and staying frames,
  // so the pass repeats until nothing changes (each pass but the last removes a frame).
  for (bool changed = true; changed;) {
    changed = false;
    for (const auto& [landmark, track] : tracks_) {
      if (!track.in_problem) continue;
      // The anchor counts as an observer: its own view is a residual on the landmark alone.
      bool leaves = leaving.count(track.anchor) > 0, stays = !leaves;
      for (const TrackObservation& o : track.observations) {
        if (o.residual >= 0) (leaving.count(o.frame) ? leaves : stays) = true;
      }
      if (!leaves || !stays) continue;
      changed |= leaving.erase(track.anchor) > 0;
      for (const TrackObservation& o : track.observations) {
        if (o.residual >= 0) changed |= leaving.erase(o.frame) > 0;
      }
    }
  }
  // The horizon's reference time as marginalize_oldest.cpp takes it.
  const double now = settings_.horizon_after_update ? t_previous_ : t_;
  const double oldest_kept = now - settings_.horizon_s - settings_.kept_poses_s - 1e-9;
  std::set<std::int64_t> kept;
  for (const WindowState& w : window_) {
    if (w.t >= oldest_kept && !leaving.count(w.frame) &&
        std::binary_search(departures.begin(), departures.end(), w.frame)) {
      kept.insert(w.frame);
    }
  }
  return kept;
}

// The velocity and bias are marginalized by the caller in the same elimination as the departing states: each
// elimination rebuilds the prior, which is dense over the window's states.
void RunningCost::keep_pose(std::int64_t frame, std::vector<cost::VariableId>& to_marginalize) {
  if (!problem_.has_variable(nav_id(frame))) return;  // already a pose
  // The frame's views, and other frames' views of the landmarks anchored in it, are taken out and added again
  // on the Pose, as ordinary reprojections (the split would re-express them through a NavState wrapper).
  for (auto& [landmark, track] : tracks_) {
    if (!track.in_problem) continue;
    for (TrackObservation& o : track.observations) {
      if (o.residual < 0 || o.frame == track.anchor || (o.frame != frame && track.anchor != frame)) continue;
      problem_.remove_residual(o.residual);
      o.residual = -2;
    }
  }
  cost::split_nav_state(problem_, nav_id(frame), pose_id(frame), velocity_id(frame));
  for (auto& [landmark, track] : tracks_) {
    for (TrackObservation& o : track.observations) {
      if (o.residual == -2) add_reprojection(landmark, track, o);
    }
  }
  to_marginalize.push_back(velocity_id(frame));
  to_marginalize.push_back(bias_id(frame));
}

}  // namespace slamlens::estimators
