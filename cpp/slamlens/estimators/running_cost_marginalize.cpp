// The marginalization move (P1 Alg. 4, Thm 4.2): states with the landmarks only they observe, landmark variables,
// and the bookkeeping of what leaves.
#include <algorithm>
#include <set>

#include "slamlens/cost/linear_prior.hpp"
#include "slamlens/estimators/running_cost.hpp"

namespace slamlens::estimators {

bool is_linear_prior(const cost::Problem& problem, cost::ResidualId id) {
  return dynamic_cast<const cost::LinearPriorResidual*>(problem.residual(id).block.get()) != nullptr;
}

// Marginalizes the frames' NavState and Bias together with the landmarks that no other window state observes
// (P1 Alg. 4 with x_M = those variables); the residuals touching them become one linear prior on the blanket.
// States an earlier call kept linearized (running_cost_delayed_marginalization.cpp) leave now; the frames' own
// states are kept so instead when their prior would hold many landmarks. With kept_poses_s the departures that
// see landmarks a staying state sees stay as poses (running_cost_kept_poses.cpp).
void RunningCost::marginalize_frames(const std::vector<std::int64_t>& departures) {
  if (departures.empty()) return;
  // Kept poses (settings.kept_poses_s) are departures that stay; a frame's delayed states still leave now.
  const std::set<std::int64_t> kept = keeps_poses() ? kept_poses(departures) : std::set<std::int64_t>{};
  std::vector<std::int64_t> frames;
  bool new_poses = false;
  for (std::int64_t f : departures) {
    if (!kept.count(f)) frames.push_back(f);
    new_poses |= kept.count(f) && problem_.has_variable(nav_id(f));
  }
  if (frames.empty() && linearized_states_.empty() && !new_poses) return;
  const std::set<std::int64_t> leaving(frames.begin(), frames.end());
  std::vector<cost::VariableId> states;
  for (std::int64_t f : frames) {
    states.push_back(body_id(f));
    if (problem_.has_variable(bias_id(f))) states.push_back(bias_id(f));  // a pose-only clone has none
  }
  if (settings_.reanchor && settings_.landmark_model == LandmarkModel::InverseDepth) {
    reanchor_landmarks(leaving);
  }
  if (settings_.drop_shared_observations) drop_shared_observations(leaving);
  std::vector<std::int64_t> landmarks;
  std::vector<cost::VariableId> landmark_ids;
  for (auto& [landmark, track] : tracks_) {
    if (!track.in_problem) continue;
    bool seen_elsewhere = false, seen_here = false;
    for (const TrackObservation& o : track.observations) {
      if (o.residual < 0) continue;
      (leaving.count(o.frame) ? seen_here : seen_elsewhere) = true;
    }
    // An inverse-depth landmark cannot outlive its anchor: it is marginalized with it.
    const bool anchor_leaves = leaving.count(track.anchor) > 0;
    if ((seen_here && !seen_elsewhere) || anchor_leaves) {
      landmark_ids.push_back(landmark_variable(landmark));
      landmarks.push_back(landmark);
    }
  }
  const bool delay = delaying_pays(states, landmark_ids);
  std::vector<cost::VariableId> ids = delay ? std::vector<cost::VariableId>{} : states;
  ids.insert(ids.end(), linearized_states_.begin(), linearized_states_.end());
  ids.insert(ids.end(), landmark_ids.begin(), landmark_ids.end());
  linearized_states_.clear();
  // The kept poses' velocities and biases leave in this same elimination (keep_pose).
  for (std::int64_t f : kept) keep_pose(f, ids);
  if (!ids.empty()) marginalize_variables(ids);
  if (delay) keep_linearized(states);
  for (std::int64_t landmark : landmarks) tracks_.erase(landmark);
  forget_frames(frames);
}

solve::MarginalizationOptions RunningCost::marginalization_options() const {
  solve::MarginalizationOptions options;
  options.first_estimate_jacobians = settings_.fej;
  options.fixed_prior_jacobian = (settings_.prior_jacobian == PriorJacobian::Fixed);
  return options;
}

// A landmark whose own information is rank-deficient when it is marginalized -- held only by a prior that one
// mono view left, after gating removed its other view (seen on the full MH_02 replay with ekf) -- carries no
// information along its undetermined direction, so that direction can be dropped: the Schur complement is
// retaken with a vanishing Tikhonov term (information 1e-6 on every marginalized direction: a 1 km prior on a
// point, far below any measurement), which changes the blanket's prior only by terms of that order. Any other
// undetermined variable is still reported.
void RunningCost::marginalize_variables(const std::vector<cost::VariableId>& ids) {
  constexpr double kVanishingInformation = 1e-6;
  solve::MarginalizationOptions options = marginalization_options();
  // The one-step filters never evaluate a cost (update()): their priors need H' and b' only, not the Cholesky
  // of H' (about a quarter of the exact swf's time, its prior being dense over ~450 landmark coordinates).
  // Policies that iterate keep the eager prior, so their convergence tests see exactly the costs they always did.
  options.defer_square_root = !settings_.until_converged() && !settings_.levenberg_marquardt();
  cost::ResidualId prior = -1;
  try {
    prior = solver_.marginalize(problem_, ids, options).prior;
  } catch (const solve::RankDeficientError& e) {
    for (cost::VariableId id : e.variables()) {
      if (id < kLandmarkBase) throw;
    }
    options.regularization = kVanishingInformation;
    prior = solver_.marginalize(problem_, ids, options).prior;
  }
  if (prior >= 0) marginalization_priors_.push_back(prior);
}

void RunningCost::marginalize_landmarks(const std::vector<std::int64_t>& landmarks) {
  std::vector<cost::VariableId> ids;
  for (std::int64_t landmark : landmarks) {
    if (problem_.has_variable(landmark_variable(landmark))) ids.push_back(landmark_variable(landmark));
  }
  if (!ids.empty()) marginalize_variables(ids);
  for (std::int64_t landmark : landmarks) tracks_.erase(landmark);
}

// Drops the frames from the window and their observations from the tracks (their residuals are gone).
void RunningCost::forget_frames(const std::vector<std::int64_t>& frames) {
  const std::set<std::int64_t> gone(frames.begin(), frames.end());
  window_.erase(std::remove_if(window_.begin(), window_.end(), [&](const WindowState& w) { return gone.count(w.frame); }),
                window_.end());
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    auto& obs = it->second.observations;
    obs.erase(std::remove_if(obs.begin(), obs.end(), [&](const TrackObservation& o) { return gone.count(o.frame); }),
              obs.end());
    if (obs.empty() && !it->second.in_problem) {
      it = tracks_.erase(it);
    } else {
      ++it;
    }
  }
  remove_weak_landmarks();
}

// A landmark variable needs at least 4 reprojection rows (two mono views or one stereo view) unless a prior
// holds it; one with fewer is removed, one held only by priors is marginalized.
void RunningCost::remove_weak_landmark(std::int64_t landmark, Track& track, std::vector<std::int64_t>& to_marginalize) {
  if (!track.in_problem) return;
  const cost::VariableId id = landmark_variable(landmark);
  int rows = 0;
  bool has_prior = false;
  for (cost::ResidualId r : problem_.variable(id).residuals) {
    if (is_linear_prior(problem_, r)) {
      has_prior = true;
    } else {
      rows += problem_.residual(r).block->residual_dim();
    }
  }
  if (rows >= 4) return;
  if (has_prior) {
    if (rows == 0) to_marginalize.push_back(landmark);
    return;
  }
  for (TrackObservation& o : track.observations) {
    if (o.residual >= 0) problem_.remove_residual(o.residual);
    o.residual = -1;
  }
  problem_.remove_variable(id);
  track.in_problem = false;
}

void RunningCost::remove_weak_landmarks() {
  std::vector<std::int64_t> to_marginalize;
  for (auto& [landmark, track] : tracks_) remove_weak_landmark(landmark, track, to_marginalize);
  if (!to_marginalize.empty()) marginalize_landmarks(to_marginalize);
}

void RunningCost::remove_weak_landmarks(const std::vector<std::int64_t>& landmarks) {
  std::vector<std::int64_t> to_marginalize;
  for (std::int64_t landmark : landmarks) {
    const auto it = tracks_.find(landmark);
    if (it != tracks_.end()) remove_weak_landmark(landmark, it->second, to_marginalize);
  }
  if (!to_marginalize.empty()) marginalize_landmarks(to_marginalize);
}

}  // namespace slamlens::estimators
