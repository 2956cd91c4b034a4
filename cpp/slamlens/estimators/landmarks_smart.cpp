// Landmark policy Smart (P2 "RI-FLS smart"; Forster et al. 2017's smart factors): landmarks are never variables.
// Each track holds at most one SmartReprojectionResidual over the window states that observe it; the residual
// re-triangulates the point and eliminates it at every linearization, so a GN step is the step with the landmark
// as a variable started at its triangulated point (P1 Thm 5.5). Per frame:
//   1. the states leaving the window are marginalized with every smart residual touching them (their
//      information goes into the prior, the landmark eliminated with them). Such a track starts over from its
//      newest observation -- a new landmark for the estimator, as GTSAM's smart factors do: the observations
//      already in the prior are never used again (no double counting), only the tie to the old point is lost;
//   2. each track observed in the new frame gets its residual rebuilt with the new observation. A new track
//      needs two states and must pass the triangulation gate (parallax, depth, reprojection error); a track that
//      cannot be triangulated (low parallax, behind a camera) has no residual and contributes nothing;
//   3. after the update the new observation is chi-square gated by its reprojection error at the point
//      triangulated from all the track's views; an outlier is left out and the residual rebuilt without it.
#include <algorithm>
#include <limits>
#include <memory>
#include <set>

#include "slamlens/estimators/policies.hpp"
#include "slamlens/models/smart_reprojection_residual.hpp"

namespace slamlens::estimators {

namespace {

// The gate a residual must pass at every linearization: the structural failures of the build-time gate, with
// half its parallax (hysteresis: a track admitted at the gate does not flicker in and out as the states move)
// and no reprojection bound (outliers are the chi-square gate's job).
models::TriangulationGate evaluation_gate(const models::TriangulationGate& gate) {
  models::TriangulationGate g = gate;
  g.min_parallax_deg = 0.5 * gate.min_parallax_deg;
  g.max_reprojection_px = std::numeric_limits<double>::infinity();
  return g;
}

class SmartTracks final : public LandmarkPolicy {
 public:
  // Step 1: the leaving states go with every smart residual touching them.
  void marginalize(RunningCost& cost, const std::vector<std::int64_t>& frames) override {
    if (frames.empty()) return;
    std::set<cost::VariableId> leaving;
    for (std::int64_t f : frames) leaving.insert(RunningCost::nav_id(f));
    for (auto& [landmark, track] : cost.tracks()) {
      if (track.smart < 0) continue;
      bool touches = false;
      for (cost::VariableId id : cost.problem().residual(track.smart).variables) touches |= leaving.count(id) > 0;
      if (!touches) continue;
      track.smart = -1;  // marginalize_frames folds the residual into the prior
      auto& obs = track.observations;
      obs.erase(std::remove_if(obs.begin(), obs.end(),
                               [&](const TrackObservation& o) { return o.frame != cost.frame(); }),
                obs.end());
    }
    cost.marginalize_frames(frames);
  }

  // Step 2: each track observed in the new frame gets its residual rebuilt with the new observation.
  void add_vision_after_marginalization(RunningCost& cost, const std::vector<FrameObservation>& observations,
                                        FrameResult& result) override {
    extended_.clear();
    for (const FrameObservation& o : observations) {
      auto it = cost.tracks().find(o.landmark);
      if (it == cost.tracks().end()) continue;
      Track& track = it->second;
      const TrackObservation& newest = track.observations.back();
      if (newest.frame != cost.frame() || !cost.uses_any_camera(newest.pixels)) continue;
      const bool extends = track.smart >= 0;
      const models::TriangulationStatus status = rebuild(cost, track, extends);
      if (status == models::TriangulationStatus::Ok) {
        extended_.push_back(o.landmark);
        ++result.landmarks_used;
      } else if (!extends && status == models::TriangulationStatus::LowParallax) {
        ++result.tracks_low_parallax;
      } else if (!extends && models::views_disagree(status)) {
        ++result.tracks_refused;
      } else if (extends) {
        // The new view broke the triangulation: keep the track as it was, without it.
        track.observations.back().rejected = true;
        ++result.landmarks_rejected;
        rebuild(cost, track, true);
      }
    }
  }

  // Step 3: chi-square gate on the newest observation of each extended track (after the step): its whitened
  // squared reprojection error at the point triangulated from all the track's views, against the 95 % quantile
  // of its 2 (mono) or 4 (stereo) dof. Returns the observations removed (the caller re-solves).
  int gate_outliers(RunningCost& cost, FrameResult& result) override {
    int removed = 0;
    double r[4];
    for (std::int64_t landmark : extended_) {
      auto it = cost.tracks().find(landmark);
      if (it == cost.tracks().end() || it->second.smart < 0) continue;
      Track& track = it->second;
      const cost::Residual& res = cost.problem().residual(track.smart);
      const auto& block = static_cast<const models::SmartReprojectionResidual&>(*res.block);
      std::vector<const double*> values;
      for (cost::VariableId id : res.variables) values.push_back(cost.problem().variable(id).value.data());
      const models::TriangulationResult tri = block.triangulate_point(values.data());
      if (tri.status != models::TriangulationStatus::Ok) continue;  // inactive: contributes nothing anyway
      const int k = block.num_variables() - 1;                     // the newest view is the last one
      if (res.variables[k] != RunningCost::nav_id(cost.frame()) ||
          !block.view_residual(values.data(), k, tri.point, r)) {
        continue;
      }
      const int dim = block.view_rows(k);
      double chi2 = 0.0;
      for (int i = 0; i < dim; ++i) chi2 += r[i] * r[i];
      if (chi2 <= cost.settings().observation_gate(dim)) continue;
      track.observations.back().rejected = true;
      rebuild(cost, track, true);
      ++removed;
    }
    extended_.clear();  // gated once per frame: the re-solve does not gate again
    result.landmarks_rejected += removed;
    result.landmarks_used -= std::min(result.landmarks_used, removed);
    return removed;
  }

  // The residuals of the tracks this frame extends.
  void measure_visual_terms(const RunningCost& cost, FrameResult& result) const override {
    double chi2 = 0.0;
    int dof = 0;
    for (const auto& [landmark, track] : cost.tracks()) {
      if (track.smart < 0 || track.last_seen != cost.frame() || !cost.problem().has_residual(track.smart)) continue;
      chi2 += cost.problem().squared_norm(track.smart);
      dof += cost.problem().residual(track.smart).block->residual_dim();
    }
    result.visual_chi2 = chi2;
    result.visual_dof = dof;
  }

 private:
  // Rebuilds the track's smart residual from its observations in window states (every camera used), gated ones
  // left out. `extends`: the track had a residual, so only the evaluation gate applies; otherwise the full
  // triangulation gate. Returns the triangulation's status: Ok when the track has a residual now.
  static models::TriangulationStatus rebuild(RunningCost& cost, Track& track, bool extends) {
    cost::Problem& problem = cost.problem();
    const EngineSettings& settings = cost.settings();
    if (track.smart >= 0) {
      problem.remove_residual(track.smart);
      track.smart = -1;
    }
    std::vector<models::SmartView> views;
    std::vector<cost::VariableId> ids;
    for (const TrackObservation& o : track.observations) {
      if (o.rejected || !cost.in_window(o.frame)) continue;
      models::SmartView view;
      view.num_cameras = 0;
      for (int c = 0; c < static_cast<int>(settings.cameras.size()); ++c) {
        if (!o.pixels.seen[c] || !cost.uses_camera(c)) continue;
        view.cameras[view.num_cameras++] = {settings.cameras[c].camera, settings.cameras[c].T_BC, o.pixels.uv[c]};
      }
      if (view.num_cameras == 0) continue;
      views.push_back(view);
      ids.push_back(RunningCost::nav_id(o.frame));
    }
    // One state alone carries no pose information (the point moves with the rigid rig).
    if (ids.size() < 2) return models::TriangulationStatus::TooFewViews;
    auto block = std::make_unique<models::SmartReprojectionResidual>(
        cost::VariableKind::NavState, std::move(views), settings.pixel_sigma, evaluation_gate(cost.triangulation()));
    std::vector<const double*> values;
    for (cost::VariableId id : ids) values.push_back(problem.variable(id).value.data());
    const models::TriangulationResult tri = extends ? block->triangulate_point(values.data())
                                                   : block->triangulate_point(values.data(), cost.triangulation());
    if (tri.status == models::TriangulationStatus::Ok) {
      track.smart = problem.add_residual(std::move(block), ids, cost.loss());
    }
    return tri.status;
  }

  std::vector<std::int64_t> extended_;  // tracks whose residual took this frame's observation
};

}  // namespace

std::unique_ptr<LandmarkPolicy> make_smart_tracks() { return std::make_unique<SmartTracks>(); }

}  // namespace slamlens::estimators
