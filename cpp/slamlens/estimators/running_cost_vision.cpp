// The vision moves on landmark variables (policies State and Msckf): a track's reprojection residuals, its
// triangulation into the cost, chi-square gating, the visual terms' measure, and dropping a frame's views (OKVIS).
#include <algorithm>
#include <memory>
#include <set>

#include "slamlens/estimators/running_cost.hpp"
#include "slamlens/models/landmark.hpp"
#include "slamlens/models/reprojection_residual.hpp"
#include "slamlens/models/triangulation.hpp"

namespace slamlens::estimators {

cost::ResidualId RunningCost::add_reprojection(std::int64_t landmark, const Track& track, TrackObservation& obs) {
  models::CameraObservation cams[models::kMaxCameras];
  int n = 0;
  for (int c = 0; c < static_cast<int>(settings_.cameras.size()); ++c) {
    if (!obs.pixels.seen[c] || !uses_camera(c)) continue;
    cams[n++] = {settings_.cameras[c].camera, settings_.cameras[c].T_BC, obs.pixels.uv[c]};
  }
  if (n == 0) return -1;
  const cost::VariableId lm = landmark_variable(landmark);
  if (settings_.landmark_model == LandmarkModel::WorldPoint) {
    obs.residual = problem_.add_residual(
        std::make_unique<models::ReprojectionResidual>(models::LandmarkModel::WorldPoint, body_kind(obs.frame),
                                                       cams, n, settings_.pixel_sigma),
        {body_id(obs.frame), lm}, loss_);
  } else if (obs.frame == track.anchor) {
    // Seen from the anchor state itself: the body pose cancels (P2 eq. 42 with i = anchor).
    obs.residual = problem_.add_residual(
        std::make_unique<models::ReprojectionResidual>(models::LandmarkModel::InverseDepthAnchorBody,
                                                       body_kind(obs.frame), cams, n, settings_.pixel_sigma,
                                                       settings_.cameras[0].T_BC),
        {lm}, loss_);
  } else {
    obs.residual = problem_.add_residual(
        std::make_unique<models::ReprojectionResidual>(models::LandmarkModel::InverseDepth, body_kind(obs.frame),
                                                       cams, n, settings_.pixel_sigma, settings_.cameras[0].T_BC,
                                                       body_kind(track.anchor)),
        {body_id(obs.frame), body_id(track.anchor), lm}, loss_);
  }
  return obs.residual;
}

// Triangulates a track from all its observations in window states (every used camera), gated on parallax, depth
// and reprojection error, and adds it as a landmark variable with one reprojection residual per observation.
// It needs views from min_landmark_frames window frames: one stereo match, which a single wrong match fakes as
// well as a right one, does not make a landmark.
models::TriangulationStatus RunningCost::try_add_landmark(std::int64_t landmark, Track& track) {
  std::vector<models::TriangulationView> views;
  std::set<std::int64_t> frames;
  for (const TrackObservation& o : track.observations) {
    if (!in_window(o.frame)) continue;
    frames.insert(o.frame);
    const manifold::Pose x = body_pose(o.frame);
    for (int c = 0; c < static_cast<int>(settings_.cameras.size()); ++c) {
      if (!o.pixels.seen[c] || !uses_camera(c)) continue;
      const manifold::Pose& T_BC = settings_.cameras[c].T_BC;
      views.push_back({&settings_.cameras[c].camera, {x.R * T_BC.R, x.R * T_BC.p + x.p}, o.pixels.uv[c]});
    }
  }
  if (views.size() < 2 || static_cast<int>(frames.size()) < settings_.min_landmark_frames) {
    return models::TriangulationStatus::TooFewViews;
  }
  const models::TriangulationResult tri = models::triangulate(views, triangulation_);
  if (tri.status != models::TriangulationStatus::Ok) return tri.status;
  if (settings_.landmark_model == LandmarkModel::WorldPoint) {
    problem_.add_variable(landmark_variable(landmark), cost::VariableKind::Point3,
                          manifold::ChartKind::TraditionalGlobal, tri.point.data());
  } else {
    // Anchored in the left camera of the oldest window state that sees it.
    for (const TrackObservation& o : track.observations) {
      if (in_window(o.frame)) {
        track.anchor = o.frame;
        break;
      }
    }
    const manifold::Pose xa = body_pose(track.anchor);
    const manifold::Pose& T_BA = settings_.cameras[0].T_BC;
    const Vec3 p_A = T_BA.R.transpose() * (xa.R.transpose() * (tri.point - xa.p) - T_BA.p);
    if (!(p_A.z() > 0.0)) return models::TriangulationStatus::BehindCamera;
    const Vec3 l = models::inverse_depth_from_point(p_A);
    problem_.add_variable(landmark_variable(landmark), cost::VariableKind::InverseDepth,
                          manifold::ChartKind::TraditionalGlobal, l.data());
  }
  for (TrackObservation& o : track.observations) {
    if (in_window(o.frame)) add_reprojection(landmark, track, o);
  }
  track.in_problem = true;
  return models::TriangulationStatus::Ok;
}

// Chi-square gating after the update: a reprojection residual of the newest frame whose whitened squared norm
// (before the robust loss, which only bounds an outlier's pull on the step) exceeds the 95 % quantile is an
// outlier; it is removed (the caller re-solves).
int RunningCost::gate_reprojections(FrameResult& result) {
  int removed = 0;
  std::vector<std::int64_t> lost_views;  // only these can have become too weak
  for (auto& [landmark, track] : tracks_) {
    if (!track.in_problem) continue;
    for (TrackObservation& o : track.observations) {
      if (o.residual < 0 || o.frame != frame_) continue;
      if (problem_.squared_norm(o.residual) > settings_.observation_gate(problem_.residual(o.residual).block->residual_dim())) {
        problem_.remove_residual(o.residual);
        o.residual = -1;
        ++removed;
        if (lost_views.empty() || lost_views.back() != landmark) lost_views.push_back(landmark);
      }
    }
  }
  result.landmarks_rejected += removed;
  result.landmarks_used -= std::min(result.landmarks_used, removed);
  if (removed > 0) remove_weak_landmarks(lost_views);
  return removed;
}

void RunningCost::measure_reprojections(FrameResult& result, bool every_view) const {
  double chi2 = 0.0;
  int dof = 0;
  for (const auto& [landmark, track] : tracks_) {
    if (!track.in_problem) continue;
    int rows = 0;
    for (const TrackObservation& o : track.observations) {
      if (o.residual < 0 || (!every_view && o.frame != frame_)) continue;
      chi2 += problem_.squared_norm(o.residual);
      rows += problem_.residual(o.residual).block->residual_dim();
    }
    // An MSCKF track's point is fitted to exactly its views: 3 of their rows are spent on it.
    dof += every_view ? std::max(rows - 3, 0) : rows;
  }
  result.visual_chi2 = chi2;
  result.visual_dof = dof;
}

void RunningCost::drop_visual_residuals(std::int64_t frame) {
  for (auto& [landmark, track] : tracks_) {
    for (TrackObservation& o : track.observations) {
      if (o.frame == frame && o.residual >= 0) {
        problem_.remove_residual(o.residual);
        o.residual = -1;
      }
    }
  }
  remove_weak_landmarks();
}

}  // namespace slamlens::estimators
