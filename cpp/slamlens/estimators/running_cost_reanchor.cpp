// Re-anchoring an inverse-depth landmark (P2 eq. 42) before its anchor state is marginalized.
//
// An inverse-depth landmark l is defined relative to its anchor x_a, so it cannot outlive x_a. Marginalizing it
// with x_a ends the track: later views of the same point start a new landmark, and the link between the views
// before and after is lost (a fixed-lag smoother on world points, e.g. GTSAM's, keeps the point while it is
// observed). Instead, while l appears in no residual but its own reprojections -- with marginalize=oldest that
// holds the first time: x_a is the oldest state observing l, so no earlier marginalization touched it -- its
// cost is the sum of those reprojections, a function of (poses, l). The map l -> l' = inverse depth of the same
// world point in the camera of x_b is a bijection for fixed poses, so re-expressing every reprojection in l' is
// an exact change of variables of the nonlinear cost: same minimum, same Hessian after elimination. x_a is then
// marginalized with its view of l' (now an ordinary two-state reprojection) and l' stays in the window, now in
// x_a's prior. x_b is the oldest staying state observing l (so l' usually goes with the next marginalization).
// The oldest staying observer is chosen rather than the newest: l' then leaves with the next marginalization
// instead of living on, entangled with ever older linearization points of the prior (measured: docs/settings.md).
//
// A landmark already in a prior is marginalized with its anchor, unless settings.reanchor_in_prior: then the
// prior's columns are rewritten by the change of variables too, to first order at the prior's linearization
// point (landmark_reanchoring.hpp), and the landmark lives until no window state observes it, as GTSAM's points
// do. The presets leave it off: it costs about 2.5x the time per frame (every such landmark joins the dense prior
// and the reduced system) and measured no better (docs/settings.md).
#include <algorithm>

#include "slamlens/estimators/running_cost.hpp"
#include "slamlens/estimators/landmark_reanchoring.hpp"

namespace slamlens::estimators {

// settings.max_reanchored bounds the re-anchored landmarks that join the leaving state's prior at once: each joins
// its dense landmark block and so the reduced system for a frame (3 unknowns each). After the first second of a
// run every landmark still tracked shares the first anchor, and all of them joining the prior (~140 on a
// 150-landmark stereo replay) quadruples that frame's factorization. Those that join are the ones seen by the
// most staying states; the others are re-anchored all the same, with the leaving states' views of them dropped
// (that information is lost, the landmark and its links to the staying states are kept). With
// settings.delayed_marginalization (the default) no re-anchored landmark joins a dense prior in the first place
// (running_cost_delayed_marginalization.cpp), so the budget only matters with it off.
void RunningCost::reanchor_landmarks(const std::set<std::int64_t>& leaving) {
  std::vector<Reanchoring> items;
  std::vector<std::pair<std::int64_t, std::int64_t>> moves;  // (landmark, new anchor frame), as items
  std::vector<std::size_t> staying_views;  // per item
  for (auto& [landmark, track] : tracks_) {
    if (!track.in_problem || !leaving.count(track.anchor)) continue;
    const cost::VariableId lm = landmark_variable(landmark);
    if (!problem_.has_variable(lm)) continue;
    std::int64_t new_anchor = -1;
    std::size_t reprojections = 0, staying = 0;
    for (const TrackObservation& o : track.observations) {
      if (o.residual < 0) continue;
      ++reprojections;
      if (leaving.count(o.frame)) continue;
      ++staying;
      if (new_anchor < 0) new_anchor = o.frame;  // in time order: the oldest
    }
    if (new_anchor < 0) continue;
    std::size_t priors = 0;
    for (cost::ResidualId r : problem_.variable(lm).residuals) {
      priors += is_linear_prior(problem_, r);
    }
    if (problem_.variable(lm).residuals.size() != reprojections + priors) continue;  // another kind of term
    if (priors > 0 && !settings_.reanchor_in_prior) continue;
    items.push_back({lm, body_id(track.anchor), body_id(new_anchor)});
    moves.emplace_back(landmark, new_anchor);
    staying_views.push_back(staying);
  }
  if (items.empty()) return;
  std::vector<bool> joins_prior(items.size(), true);
  const std::size_t budget = static_cast<std::size_t>(settings_.max_reanchored);
  if (budget > 0 && items.size() > budget) {
    std::vector<std::size_t> order(items.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return staying_views[a] > staying_views[b]; });
    for (std::size_t k = budget; k < order.size(); ++k) joins_prior[order[k]] = false;
  }
  // Values and priors first (false: behind the new anchor's camera -- marginalized with its anchor as before),
  // then every reprojection again with the new anchor.
  const std::vector<bool> done =
      reanchor_inverse_depth(problem_, items, settings_.cameras[0].T_BC, settings_.fej);
  for (std::size_t i = 0; i < moves.size(); ++i) {
    if (!done[i]) continue;
    Track& track = tracks_.at(moves[i].first);
    for (TrackObservation& o : track.observations) {
      if (o.residual < 0) continue;
      problem_.remove_residual(o.residual);
      o.residual = -2;  // to be re-added below
    }
    track.anchor = moves[i].second;
    for (TrackObservation& o : track.observations) {
      if (o.residual != -2) continue;
      if (joins_prior[i] || !leaving.count(o.frame)) {
        add_reprojection(moves[i].first, track, o);
      } else {
        o.residual = -1;  // beyond the budget: the leaving view is dropped
      }
    }
  }
}

}  // namespace slamlens::estimators
