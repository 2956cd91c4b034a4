#include "slamlens/estimators/engine.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <set>

#include "slamlens/cost/linear_prior.hpp"
#include "slamlens/models/reprojection_residual.hpp"
#include "slamlens/cost/storage.hpp"
#include "slamlens/estimators/window_policy.hpp"
#include "slamlens/models/landmark.hpp"
#include "slamlens/models/triangulation.hpp"
#include "slamlens/solve/errors.hpp"

namespace slamlens::estimators {

namespace {

models::ImuErrorConvention convention_of(const EngineSettings& settings) {
  if (settings.imu_error == ImuError::Body) return models::ImuErrorConvention::Body;
  return settings.chart == manifold::ChartKind::RightInvariant ? models::ImuErrorConvention::RightInvariant
                                                               : models::ImuErrorConvention::Traditional;
}

bool is_prior(const cost::Problem& problem, cost::ResidualId id) {
  return dynamic_cast<const cost::LinearPriorResidual*>(problem.residual(id).block.get()) != nullptr;
}

}  // namespace

namespace {

EngineSettings validated(const EngineSettings& settings) {
  settings.validate();
  return settings.as_used();
}

}  // namespace

Engine::Engine(const EngineSettings& settings)
    : settings_(validated(settings)),
      loss_(settings_.loss()),
      triangulation_{settings_.min_parallax_deg, settings_.min_depth, settings_.max_depth,
                     settings_.max_triangulation_px} {}

manifold::NavState Engine::nav_value(std::int64_t frame) const {
  return cost::load_nav_state(problem_.variable(nav_id(frame)).value.data());
}

Vec6 Engine::bias_value(std::int64_t frame) const {
  return Eigen::Map<const Vec6>(problem_.variable(bias_id(frame)).value.data());
}

bool Engine::in_window(std::int64_t frame) const {
  return problem_.has_variable(nav_id(frame)) || problem_.has_variable(pose_id(frame));
}

std::vector<StateEstimate> Engine::window_states() const {
  std::vector<StateEstimate> out;
  for (const WindowState& w : window_) {
    if (problem_.has_variable(nav_id(w.frame))) {
      out.push_back({w.frame, w.t, nav_value(w.frame), bias_value(w.frame)});
    } else {
      const manifold::Pose T = body_pose(w.frame);
      out.push_back({w.frame, w.t, {T.R, Vec3::Zero(), T.p}, Vec6::Zero(), true});
    }
  }
  return out;
}

int Engine::finalize() {
  solve::ConvergenceCriteria criteria;
  criteria.max_iterations = std::max(settings_.max_iterations, 20);
  criteria.levenberg_marquardt = settings_.levenberg_marquardt();
  try {
    // Moved biases re-preintegrate their intervals; a few rounds until none moves far any more.
    int iterations = solver_.solve(problem_, criteria).iterations;
    for (int round = 0; round < 3 && reintegrate_moved_intervals() > 0; ++round) {
      iterations += solver_.solve(problem_, criteria).iterations;
    }
    return iterations;
  } catch (const std::exception& e) {
    throw EstimatorFailure(frame_, t_, std::string("final solve failed: ") + e.what());
  }
}

FrameResult Engine::initialize(double t, const manifold::NavState& x0, const Vec6& bias0, const Mat15& P0,
                               const std::vector<TimedImuSample>& imu,
                               const std::vector<FrameObservation>& observations) {
  const auto start = std::chrono::steady_clock::now();
  if (frame_ >= 0) throw std::logic_error("Engine::initialize called twice");
  frame_ = 0;
  t_ = t;
  double storage[15];
  cost::store_nav_state(x0, storage);
  problem_.add_variable(nav_id(0), cost::VariableKind::NavState, settings_.chart, storage);
  problem_.add_variable(bias_id(0), cost::VariableKind::Bias, manifold::ChartKind::TraditionalGlobal, bias0.data());
  // P1 Alg. 2 line 1: the running cost starts as ||x_0 [-] mu_0||^2_{Sigma_0^{-1}}; S = L^{-1} for P0 = L L^T.
  const Eigen::LLT<Mat15> llt(P0);
  if (llt.info() != Eigen::Success) throw std::invalid_argument("initial covariance is not positive definite");
  const Eigen::MatrixXd S = llt.matrixL().solve(Mat15::Identity());
  std::vector<std::vector<double>> x_star{std::vector<double>(storage, storage + 15),
                                          std::vector<double>(bias0.data(), bias0.data() + 6)};
  auto prior = std::make_unique<cost::LinearPriorResidual>(
      std::vector<cost::VariableKind>{cost::VariableKind::NavState, cost::VariableKind::Bias}, x_star, S,
      Eigen::VectorXd::Zero(15));
  prior->set_fixed_jacobian((settings_.prior_jacobian == PriorJacobian::Fixed));
  problem_.add_residual(std::move(prior), {nav_id(0), bias_id(0)});
  window_.push_back({0, t, true});
  if (!imu.empty()) {
    last_imu_ = imu.back();
    have_imu_ = true;
  }
  FrameResult result;
  record_observations(observations);
  if (settings_.landmarks == Landmarks::State) add_visual_residuals_state_policy(observations, result);
  result.iterations = update(result);
  return finish(result, start);
}

double Engine::add_state(double t, const std::vector<TimedImuSample>& imu) {
  if (!(t > t_)) throw EstimatorFailure(frame_ + 1, t, "frame time does not increase");
  if (!have_imu_ && imu.empty()) throw EstimatorFailure(frame_ + 1, t, "no IMU samples between frames");
  const std::int64_t prev = frame_;
  const manifold::NavState x_prev = nav_value(prev);
  const Vec6 b_prev = bias_value(prev);
  models::ImuPreintegration pim(settings_.imu_noise, b_prev.head<3>(), b_prev.tail<3>(), settings_.gravity,
                                imu.size() + 2, settings_.imu_integration);
  const double gap = integrate_interval(pim, have_imu_ ? last_imu_ : imu.front(), imu, t_, t);
  if (!imu.empty()) {
    last_imu_ = imu.back();
    have_imu_ = true;
  }
  ++frame_;
  t_previous_ = t_;
  t_ = t;
  double storage[15];
  cost::store_nav_state(pim.predict(x_prev, b_prev.head<3>(), b_prev.tail<3>()), storage);
  problem_.add_variable(nav_id(frame_), cost::VariableKind::NavState, settings_.chart, storage);
  problem_.add_variable(bias_id(frame_), cost::VariableKind::Bias, manifold::ChartKind::TraditionalGlobal,
                        b_prev.data());
  imu_residuals_[frame_] =
      problem_.add_residual(std::make_unique<models::ImuResidual>(pim, convention_of(settings_),
                                                                  settings_.imu_jacobians, x_prev),
                            {nav_id(prev), bias_id(prev), nav_id(frame_), bias_id(frame_)});
  window_.push_back({frame_, t, false});
  return gap;
}

bool Engine::uses_any_camera(const FrameObservation& o) const {
  for (int c = 0; c < models::kMaxCameras; ++c) {
    if (o.seen[c] && uses_camera(c)) return true;
  }
  return false;
}

void Engine::record_observations(const std::vector<FrameObservation>& observations) {
  std::size_t shared_with_keyframes = 0;
  std::set<std::int64_t> keyframes;
  for (const WindowState& w : window_) {
    if (w.keyframe && w.frame != frame_) keyframes.insert(w.frame);
  }
  for (const FrameObservation& o : observations) {
    if (!uses_any_camera(o)) continue;
    Track& track = tracks_[o.landmark];
    for (const TrackObservation& prev : track.observations) {
      if (keyframes.count(prev.frame)) {
        ++shared_with_keyframes;
        break;
      }
    }
    track.observations.push_back({frame_, o, -1});
    track.last_seen = frame_;
  }
  if (settings_.marginalize == Marginalize::Okvis && frame_ > 0) {
    window_.back().keyframe = is_new_keyframe(observations.size(), shared_with_keyframes);
  }
}

cost::ResidualId Engine::add_reprojection(std::int64_t landmark, const Track& track, TrackObservation& obs) {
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
models::TriangulationStatus Engine::try_add_landmark(std::int64_t landmark, Track& track) {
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

void Engine::add_visual_residuals_state_policy(const std::vector<FrameObservation>& observations,
                                               FrameResult& result) {
  for (const FrameObservation& o : observations) {
    auto it = tracks_.find(o.landmark);
    if (it == tracks_.end()) continue;
    Track& track = it->second;
    if (track.in_problem) {
      if (add_reprojection(o.landmark, track, track.observations.back()) >= 0) ++result.landmarks_used;
    } else {
      const models::TriangulationStatus status = try_add_landmark(o.landmark, track);
      if (status == models::TriangulationStatus::Ok) {
        ++result.landmarks_used;
      } else if (status == models::TriangulationStatus::LargeReprojectionError ||
                 status == models::TriangulationStatus::BehindCamera) {
        // The views disagree: one of them is a wrong match. Kept, it would fail every later attempt, so the
        // track starts again from this frame's view.
        track.observations.erase(track.observations.begin(), track.observations.end() - 1);
      }
    }
  }
}

// P1 Alg. 2 lines 11-16: the tracks to use now are those not observed in the newest frame (S_z,2) and those seen
// by a clone about to be dropped (S_z,1). Returns the landmarks added to the cost.
std::vector<std::int64_t> Engine::add_msckf_tracks(const std::vector<std::int64_t>& dropped_clones,
                                                   FrameResult& result) {
  const std::set<std::int64_t> dropping(dropped_clones.begin(), dropped_clones.end());
  std::vector<std::int64_t> used;
  std::vector<std::int64_t> finished;
  for (auto& [landmark, track] : tracks_) {
    const bool lost = track.last_seen < frame_;
    bool seen_by_dropped = false;
    for (const TrackObservation& o : track.observations) seen_by_dropped |= dropping.count(o.frame) > 0;
    if (!lost && !seen_by_dropped) continue;
    // A track seen from one clone only carries no information on the poses (its stereo rows fix the point
    // alone): an MSCKF uses matured tracks, seen from at least two clones.
    std::set<std::int64_t> clones;
    for (const TrackObservation& o : track.observations) {
      if (in_window(o.frame)) clones.insert(o.frame);
    }
    if (clones.size() >= 2 && try_add_landmark(landmark, track) == models::TriangulationStatus::Ok) {
      used.push_back(landmark);
      ++result.landmarks_used;
    } else if (lost) {
      finished.push_back(landmark);
    }
  }
  for (std::int64_t landmark : finished) tracks_.erase(landmark);
  return used;
}

int Engine::update(FrameResult& result) {
  int iterations = 0;
  auto solve_once = [&]() {
    if (settings_.until_converged()) {
      solve::ConvergenceCriteria criteria;
      criteria.max_iterations = settings_.max_iterations;
      criteria.relative_cost_tolerance = settings_.cost_tolerance;
      criteria.model_tolerance = settings_.model_tolerance;
      criteria.levenberg_marquardt = settings_.levenberg_marquardt();
      iterations += solver_.solve(problem_, criteria).iterations;
    } else {
      if (settings_.levenberg_marquardt()) {
        solver_.levenberg_marquardt_step(problem_);
      } else {
        // One step per update uses no cost: the priors' square roots stay deferred (marginalize_variables).
        solve::StepOptions step;
        step.evaluate_cost = false;
        solver_.gauss_newton_step(problem_, step);
      }
      ++iterations;
    }
  };
  // A landmark whose views are (nearly) degenerate -- low parallax in a mono window, views lost to OKVIS'
  // dropped terms, or views removed by the gate -- makes its 3x3 block singular; it is dropped (counted in
  // landmarks_undetermined) and the step retried. Each retry removes at least one landmark.
  // A reduced system that is only numerically indefinite (states named, no landmark to drop: an ill-conditioned
  // step, seen with 10 % outliers in swf) gets one damped Levenberg-Marquardt step instead, which is positive
  // definite; a preset that already damps reports it.
  auto steps = [&]() {
    for (;;) {
      try {
        solve_once();
        return;
      } catch (const solve::RankDeficientError& e) {
        const int dropped = drop_undetermined_landmarks(e.variables());
        if (dropped == 0) {
          if (settings_.levenberg_marquardt()) throw;
          solver_.levenberg_marquardt_step(problem_);
          ++iterations;
          return;
        }
        result.landmarks_undetermined += dropped;
        result.landmarks_used -= std::min(result.landmarks_used, dropped);
      }
    }
  };
  steps();
  if (gate_outliers(result) + gate_smart_outliers(result) > 0) steps();
  measure_visual_terms(result);
  // The next marginalization and the next frame's steps use intervals preintegrated near the new biases.
  result.reintegrations += reintegrate_moved_intervals();
  return iterations;
}

// An undetermined landmark is removed with its reprojections; one a marginalization prior also holds is
// marginalized instead (its information in the prior is kept on the prior's other variables; the undetermined
// directions get the vanishing regularization of marginalize_variables).
int Engine::drop_undetermined_landmarks(const std::vector<cost::VariableId>& variables) {
  int dropped = 0;
  std::vector<std::int64_t> held_by_priors;
  for (cost::VariableId id : variables) {
    if (id < kLandmarkBase || !problem_.has_variable(id)) continue;
    auto it = tracks_.find(id - kLandmarkBase);
    if (it == tracks_.end()) continue;
    bool has_prior = false;
    for (cost::ResidualId r : problem_.variable(id).residuals) has_prior |= is_prior(problem_, r);
    if (has_prior) {
      held_by_priors.push_back(it->first);
      ++dropped;
      continue;
    }
    for (TrackObservation& o : it->second.observations) {
      if (o.residual >= 0) problem_.remove_residual(o.residual);
      o.residual = -1;
    }
    problem_.remove_variable(id);
    tracks_.erase(it);
    ++dropped;
  }
  if (!held_by_priors.empty()) marginalize_landmarks(held_by_priors);
  return dropped;
}

void Engine::measure_visual_terms(FrameResult& result) const {
  double chi2 = 0.0;
  int dof = 0;
  const bool msckf = settings_.landmarks == Landmarks::Msckf;
  for (const auto& [landmark, track] : tracks_) {
    if (settings_.landmarks == Landmarks::Smart) {
      if (track.smart < 0 || track.last_seen != frame_ || !problem_.has_residual(track.smart)) continue;
      chi2 += problem_.squared_norm(track.smart);
      dof += problem_.residual(track.smart).block->residual_dim();
      continue;
    }
    if (!track.in_problem) continue;
    int rows = 0;
    for (const TrackObservation& o : track.observations) {
      if (o.residual < 0 || (!msckf && o.frame != frame_)) continue;
      chi2 += problem_.squared_norm(o.residual);
      rows += problem_.residual(o.residual).block->residual_dim();
    }
    // An MSCKF track's point is fitted to exactly these views: 3 of its rows are spent on it.
    dof += msckf ? std::max(rows - 3, 0) : rows;
  }
  result.visual_chi2 = chi2;
  result.visual_dof = dof;
}

std::string Engine::describe_variable(cost::VariableId id) const {
  auto frame_text = [&](std::int64_t frame) {
    std::string text = "frame " + std::to_string(frame);
    for (const WindowState& w : window_) {
      if (w.frame != frame) continue;
      char t[32];
      std::snprintf(t, sizeof t, " (t = %.2f s)", w.t);
      text += t;
    }
    return text;
  };
  if (id >= kLandmarkBase) {
    const std::int64_t landmark = id - kLandmarkBase;
    std::string text = "landmark " + std::to_string(landmark);
    const auto it = tracks_.find(landmark);
    if (it != tracks_.end() && !it->second.observations.empty()) {
      const auto& obs = it->second.observations;
      text += " (seen by frames " + std::to_string(obs.front().frame) + "-" + std::to_string(obs.back().frame) + ")";
    }
    return text;
  }
  if (id >= kCloneBase) {
    return std::string((id - kCloneBase) % 2 ? "the velocity of " : "the pose of ") + frame_text((id - kCloneBase) / 2);
  }
  return std::string(id % 2 ? "the IMU biases of " : "the state of ") + frame_text(id / 2);
}

std::string Engine::describe_rank_deficiency(const solve::RankDeficientError& e) const {
  std::string names;
  const std::size_t shown = std::min<std::size_t>(e.variables().size(), 5);
  for (std::size_t i = 0; i < shown; ++i) names += (i ? ", " : "") + describe_variable(e.variables()[i]);
  if (e.variables().size() > shown) names += " and " + std::to_string(e.variables().size() - shown) + " more";
  return e.context() + ": " + names + " not determined by the measurements";
}

// Chi-square gating after the update: a reprojection residual of the newest frame whose whitened squared norm
// (before the robust loss, which only bounds an outlier's pull on the step) exceeds the 95 % quantile is an
// outlier; it is removed (the caller re-solves).
int Engine::gate_outliers(FrameResult& result) {
  int removed = 0;
  for (auto& [landmark, track] : tracks_) {
    if (!track.in_problem) continue;
    for (TrackObservation& o : track.observations) {
      if (o.residual < 0 || o.frame != frame_) continue;
      if (problem_.squared_norm(o.residual) > settings_.observation_gate(problem_.residual(o.residual).block->residual_dim())) {
        problem_.remove_residual(o.residual);
        o.residual = -1;
        ++removed;
      }
    }
  }
  result.landmarks_rejected += removed;
  result.landmarks_used -= std::min(result.landmarks_used, removed);
  if (removed > 0) remove_weak_landmarks();
  return removed;
}

std::vector<std::int64_t> Engine::frames_leaving_before_update() const {
  std::vector<std::int64_t> leaving;
  if (settings_.marginalize != Marginalize::Oldest) return leaving;
  if (settings_.horizon_s > 0.0) {
    // GTSAM's fixed-lag smoothers (and P2's RI-FLS built on them) update first and then marginalize the states
    // older than the lag: a state leaves after the update of the first frame more than horizon_s after it.
    // Deferred to before the next update, that marginalization happens at the same estimate.
    const double now = settings_.horizon_after_update ? t_previous_ : t_;
    for (const WindowState& w : window_) {
      if (w.t < now - settings_.horizon_s - 1e-9) leaving.push_back(w.frame);
    }
  } else {
    const std::size_t n = static_cast<std::size_t>(settings_.window);
    for (std::size_t i = 0; i + n < window_.size(); ++i) leaving.push_back(window_[i].frame);
  }
  return leaving;
}

// OKVIS (Leutenegger et al. 2015): a state leaving the IMU window keeps its place only if it is a keyframe;
// a non-keyframe's visual terms are dropped and its state marginalized (the IMU chain through it becomes a
// prior). When more than `keyframes` keyframes are left, the oldest is marginalized with its landmarks.
void Engine::apply_okvis_policy() {
  const std::size_t imu_window = static_cast<std::size_t>(settings_.window);
  std::vector<std::int64_t> leaving;
  std::size_t keyframes_outside = 0;
  for (std::size_t i = 0; i + imu_window < window_.size(); ++i) {
    if (window_[i].keyframe) {
      ++keyframes_outside;
    } else {
      drop_visual_residuals(window_[i].frame);
      leaving.push_back(window_[i].frame);
    }
  }
  if (!leaving.empty()) marginalize_frames(leaving);
  leaving.clear();
  for (std::size_t i = 0; keyframes_outside > static_cast<std::size_t>(settings_.keyframes) && i < window_.size();
       ++i) {
    if (window_[i].keyframe) {
      leaving.push_back(window_[i].frame);
      --keyframes_outside;
    }
  }
  if (!leaving.empty()) marginalize_frames(leaving);
}

void Engine::drop_visual_residuals(std::int64_t frame) {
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

// Marginalizes the frames' NavState and Bias together with the landmarks that no other window state observes
// (P1 Alg. 4 with x_M = those variables); the residuals touching them become one linear prior on the blanket.
void Engine::marginalize_frames(const std::vector<std::int64_t>& frames) {
  if (frames.empty()) return;
  const std::set<std::int64_t> leaving(frames.begin(), frames.end());
  std::vector<cost::VariableId> ids;
  for (std::int64_t f : frames) {
    ids.push_back(body_id(f));
    if (problem_.has_variable(bias_id(f))) ids.push_back(bias_id(f));  // a pose-only clone has none
  }
  if (settings_.reanchor && settings_.landmark_model == LandmarkModel::InverseDepth) {
    reanchor_landmarks(leaving);
  }
  if (settings_.drop_shared_observations) drop_shared_observations(leaving);
  std::vector<std::int64_t> landmarks;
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
      ids.push_back(landmark_variable(landmark));
      landmarks.push_back(landmark);
    }
  }
  marginalize_variables(ids);
  for (std::int64_t landmark : landmarks) tracks_.erase(landmark);
  forget_frames(frames);
}

// A landmark whose own information is rank-deficient when it is marginalized -- held only by a prior that one
// mono view left, after gating removed its other view (seen on the full MH_02 replay with ekf) -- carries no
// information along its undetermined direction, so that direction can be dropped: the Schur complement is
// retaken with a vanishing Tikhonov term (information 1e-6 on every marginalized direction: a 1 km prior on a
// point, far below any measurement), which changes the blanket's prior only by terms of that order. Any other
// undetermined variable is still reported.
solve::MarginalizationOptions Engine::marginalization_options() const {
  solve::MarginalizationOptions options;
  options.first_estimate_jacobians = settings_.fej;
  options.fixed_prior_jacobian = (settings_.prior_jacobian == PriorJacobian::Fixed);
  return options;
}

void Engine::marginalize_variables(const std::vector<cost::VariableId>& ids) {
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

void Engine::marginalize_landmarks(const std::vector<std::int64_t>& landmarks) {
  std::vector<cost::VariableId> ids;
  for (std::int64_t landmark : landmarks) {
    if (problem_.has_variable(landmark_variable(landmark))) ids.push_back(landmark_variable(landmark));
  }
  if (!ids.empty()) marginalize_variables(ids);
  for (std::int64_t landmark : landmarks) tracks_.erase(landmark);
}

// Drops the frames from the window and their observations from the tracks (their residuals are gone).
void Engine::forget_frames(const std::vector<std::int64_t>& frames) {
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
void Engine::remove_weak_landmarks() {
  std::vector<std::int64_t> to_marginalize;
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    Track& track = it->second;
    if (!track.in_problem) {
      ++it;
      continue;
    }
    const cost::VariableId id = landmark_variable(it->first);
    int rows = 0;
    bool has_prior = false;
    for (cost::ResidualId r : problem_.variable(id).residuals) {
      if (is_prior(problem_, r)) {
        has_prior = true;
      } else {
        rows += problem_.residual(r).block->residual_dim();
      }
    }
    if (rows >= 4) {
      ++it;
    } else if (has_prior) {
      if (rows == 0) to_marginalize.push_back(it->first);
      ++it;
    } else {
      for (TrackObservation& o : track.observations) {
        if (o.residual >= 0) problem_.remove_residual(o.residual);
        o.residual = -1;
      }
      problem_.remove_variable(id);
      track.in_problem = false;
      ++it;
    }
  }
  if (!to_marginalize.empty()) marginalize_landmarks(to_marginalize);
}

FrameResult Engine::process_frame(double t, const std::vector<TimedImuSample>& imu,
                                  const std::vector<FrameObservation>& observations) {
  const auto start = std::chrono::steady_clock::now();
  if (frame_ < 0) throw std::logic_error("Engine::process_frame before initialize");
  FrameResult result;
  try {
    result.imu_gap_s = add_state(t, imu);
    record_observations(observations);
    if (settings_.landmarks == Landmarks::State) {
      add_visual_residuals_state_policy(observations, result);
      if (settings_.marginalize == Marginalize::Okvis) {
        apply_okvis_policy();
      } else {
        marginalize_frames(frames_leaving_before_update());
      }
      result.iterations = update(result);
    } else if (settings_.landmarks == Landmarks::Smart) {
      marginalize_frames_with_smart_tracks(frames_leaving_before_update());
      add_smart_residuals(observations, result);
      result.iterations = update(result);
    } else {
      // P1 Alg. 2 lines 24-25: the previous IMU state keeps its pose only (its velocity and bias marginalized
      // with the IMU residual to x_k: the propagation) before this frame's update.
      if (settings_.clones == Clones::Pose) make_pose_clone(frame_ - 1);
      // The clones to drop are chosen once: the update and the landmark marginalization leave the window as is.
      std::vector<std::int64_t> dropped;
      const std::size_t max_clones = static_cast<std::size_t>(settings_.window);
      for (std::size_t i : settings_.marginalize == Marginalize::MsckfSliding
                               ? sliding_clones_to_drop(window_.size(), max_clones)
                               : msckf_clones_to_drop(window_.size(), max_clones)) {
        dropped.push_back(window_[i].frame);
      }
      const std::vector<std::int64_t> used = add_msckf_tracks(dropped, result);
      result.iterations = update(result);
      marginalize_landmarks(used);
      marginalize_frames(dropped);
    }
  } catch (const EstimatorFailure&) {
    throw;
  } catch (const solve::RankDeficientError& e) {
    throw EstimatorFailure(frame_, t, describe_rank_deficiency(e));
  } catch (const std::exception& e) {
    throw EstimatorFailure(frame_, t, e.what());
  }
  return finish(result, start);
}

FrameResult Engine::finish(FrameResult result, std::chrono::steady_clock::time_point start) {
  result.state = {frame_, t_, nav_value(frame_), bias_value(frame_)};
  const manifold::NavState& x = result.state.x;
  if (!x.R.allFinite() || !x.v.allFinite() || !x.p.allFinite() || !result.state.bias.allFinite()) {
    throw EstimatorFailure(frame_, t_, "divergence: the estimate is not finite");
  }
  if (x.v.norm() > settings_.divergence_speed) {
    throw EstimatorFailure(frame_, t_, "divergence: speed " + std::to_string(x.v.norm()) + " m/s");
  }
  frames_without_landmarks_ = result.landmarks_used > 0 || frame_ == 0 ? 0 : frames_without_landmarks_ + 1;
  if (frames_without_landmarks_ > settings_.max_frames_without_landmarks) {
    throw EstimatorFailure(frame_, t_, "no usable landmarks for " + std::to_string(frames_without_landmarks_) +
                                           " frames");
  }
  try {
    // From the last GN step's factorization when the problem has not changed since (the EKF convention:
    // the covariance at that step's linearization point); otherwise the solver refactorizes. A landmark the
    // factorization finds undetermined (its views gated away after the step) is dropped, as in update().
    for (;;) {
      try {
        result.covariance = solver_.step_covariance(problem_, {nav_id(frame_), bias_id(frame_)});
        break;
      } catch (const solve::RankDeficientError& e) {
        const int dropped = drop_undetermined_landmarks(e.variables());
        if (dropped == 0) throw;
        result.landmarks_undetermined += dropped;
      }
    }
  } catch (const solve::RankDeficientError& e) {
    throw EstimatorFailure(frame_, t_, "covariance recovery failed: " + describe_rank_deficiency(e));
  } catch (const std::exception& e) {
    throw EstimatorFailure(frame_, t_, std::string("covariance recovery failed: ") + e.what());
  }
  for (const auto& [landmark, track] : tracks_) result.landmarks_in_window += track.in_problem || track.smart >= 0;
  result.landmarks_in_priors = landmarks_in_priors();
  result.states_in_window = static_cast<int>(window_.size());
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace slamlens::estimators
