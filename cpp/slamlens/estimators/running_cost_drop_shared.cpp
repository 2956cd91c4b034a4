// RunningCost::drop_shared_observations (EngineSettings::drop_shared_observations, an opt-in approximation) and the
// count of landmarks held by priors that shows what it avoids.
//
// Marginalizing a state x_M that observed landmarks l still seen by staying states leaves a prior over x_K =
// (staying states, those l) whose landmark block is dense (P1 eq. 9: H' = H_KK - H_KM H_MM^{-1} H_MK couples every
// pair of l through x_M). Each following marginalization carries it on, so the exact sliding-window filter's
// reduced system holds 3 unknowns per landmark any marginalized state saw; with long tracks that is most of them.
// Dropping x_M's views of those l first (instead of marginalizing them) keeps every prior over states only, at the
// price of their information: the sparsification of VINS-Mono-style windows, never the default.
#include <algorithm>

#include "slamlens/estimators/running_cost.hpp"

namespace slamlens::estimators {

void RunningCost::drop_shared_observations(const std::set<std::int64_t>& leaving) {
  for (auto& [landmark, track] : tracks_) {
    // An inverse-depth landmark anchored in a leaving state is marginalized with it (marginalize_frames).
    if (!track.in_problem || leaving.count(track.anchor) > 0) continue;
    bool seen_by_staying = false;
    for (const TrackObservation& o : track.observations) {
      seen_by_staying |= o.residual >= 0 && leaving.count(o.frame) == 0;
    }
    if (!seen_by_staying) continue;  // seen by leaving states only: marginalized with them
    for (TrackObservation& o : track.observations) {
      if (o.residual >= 0 && leaving.count(o.frame) > 0) {
        problem_.remove_residual(o.residual);
        o.residual = -1;
      }
    }
  }
  // A landmark left with too few rows is removed by forget_frames() after the marginalization.
}

// From the priors marginalizations left (a handful: each usually absorbs the previous one), not by scanning every
// landmark's residuals, so that it costs next to nothing per frame.
int RunningCost::landmarks_in_priors() {
  std::vector<cost::VariableId> landmarks;
  marginalization_priors_.erase(std::remove_if(marginalization_priors_.begin(), marginalization_priors_.end(),
                                               [&](cost::ResidualId r) { return !problem_.has_residual(r); }),
                                marginalization_priors_.end());
  for (cost::ResidualId r : marginalization_priors_) {
    for (cost::VariableId v : problem_.residual(r).variables) {
      if (v >= kLandmarkBase) landmarks.push_back(v);
    }
  }
  std::sort(landmarks.begin(), landmarks.end());
  return static_cast<int>(std::unique(landmarks.begin(), landmarks.end()) - landmarks.begin());
}

}  // namespace slamlens::estimators
