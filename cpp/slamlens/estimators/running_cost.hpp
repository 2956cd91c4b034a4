#pragma once
// The running cost c(x) = ||C(x)||^2 every preset keeps (DESIGN.md Sec. 1; P1 Sec. IV), with the moves the
// policies (policies.hpp) are made of: the window of navigation states, the landmark tracks, and the operations
// on them -- propagate (add a state and its IMU residual), add reprojections, Gauss-Newton step(s) with
// chi-square gating, marginalize states or landmarks (P1 Alg. 4), report the newest state with its covariance.
// Which move happens when is the policies' and the engine's (engine.cpp).
//
// Files: running_cost.cpp (variables, propagation, report), running_cost_update.cpp (the step and its
// failures), running_cost_vision.cpp (reprojections), running_cost_marginalize.cpp, running_cost_clones.cpp
// (MSCKF pose clones), running_cost_reanchor.cpp, running_cost_kept_poses.cpp, running_cost_drop_shared.cpp,
// running_cost_imu.cpp (re-preintegration).
#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "slamlens/cost/problem.hpp"
#include "slamlens/estimators/engine_settings.hpp"
#include "slamlens/estimators/frame_io.hpp"
#include "slamlens/estimators/imu_interval.hpp"
#include "slamlens/models/triangulation.hpp"
#include "slamlens/solve/errors.hpp"
#include "slamlens/solve/incremental_solver.hpp"
#include "slamlens/solve/solver.hpp"

namespace slamlens::estimators {

class LandmarkPolicy;

struct WindowState {
  std::int64_t frame;
  double t;
  bool keyframe;
};

struct TrackObservation {
  std::int64_t frame;
  FrameObservation pixels;
  cost::ResidualId residual = -1;
  bool rejected = false;  // policy Smart: removed by chi-square gating, left out of the track's smart residual
};

struct Track {
  std::vector<TrackObservation> observations;
  bool in_problem = false;
  std::int64_t last_seen = -1;
  std::int64_t anchor = -1;     // anchor state of an inverse-depth landmark
  cost::ResidualId smart = -1;  // policy Smart: the track's smart residual
};

// Whether the residual is a linear prior (the initial one or a marginalization's).
bool is_linear_prior(const cost::Problem& problem, cost::ResidualId id);

class RunningCost {
 public:
  explicit RunningCost(const EngineSettings& settings);  // settings as used (EngineSettings::as_used)
  RunningCost(const RunningCost&) = delete;  // owns a Problem (unique residual blocks)
  RunningCost& operator=(const RunningCost&) = delete;

  // Variable ids: frame k's NavState and Bias; a landmark; a pose-only clone's Pose (and its velocity while it
  // is being marginalized).
  static cost::VariableId nav_id(std::int64_t frame) { return 2 * frame; }
  static cost::VariableId bias_id(std::int64_t frame) { return 2 * frame + 1; }
  static constexpr cost::VariableId kLandmarkBase = cost::VariableId(1) << 50;
  static cost::VariableId landmark_variable(std::int64_t landmark) { return kLandmarkBase + landmark; }
  static constexpr cost::VariableId kCloneBase = cost::VariableId(1) << 48;
  static cost::VariableId pose_id(std::int64_t frame) { return kCloneBase + 2 * frame; }
  static cost::VariableId velocity_id(std::int64_t frame) { return kCloneBase + 2 * frame + 1; }

  const EngineSettings& settings() const { return settings_; }
  const cost::Problem& problem() const { return problem_; }
  cost::Problem& problem() { return problem_; }
  const std::deque<WindowState>& window() const { return window_; }
  void set_newest_keyframe(bool keyframe) { window_.back().keyframe = keyframe; }
  std::map<std::int64_t, Track>& tracks() { return tracks_; }
  const std::map<std::int64_t, Track>& tracks() const { return tracks_; }
  const cost::LossFunction& loss() const { return loss_; }
  const models::TriangulationGate& triangulation() const { return triangulation_; }
  std::int64_t frame() const { return frame_; }
  double t() const { return t_; }
  double t_previous() const { return t_previous_; }  // the previous frame's time (horizon_after_update)
  int reintegrations() const { return reintegrations_; }  // IMU intervals re-preintegrated so far
  bool started() const { return frame_ >= 0; }

  // Whether the estimator uses camera c's pixels (all cameras, or only camera 0 with settings.stereo off).
  bool uses_camera(int c) const { return c < static_cast<int>(settings_.cameras.size()) && (c == 0 || settings_.stereo); }
  bool uses_any_camera(const FrameObservation& o) const;

  // The variable holding the frame's body pose: its NavState, or its Pose once it is a pose-only clone.
  cost::VariableId body_id(std::int64_t frame) const;
  cost::VariableKind body_kind(std::int64_t frame) const;
  manifold::Pose body_pose(std::int64_t frame) const;
  manifold::NavState nav_value(std::int64_t frame) const;
  Vec6 bias_value(std::int64_t frame) const;
  bool in_window(std::int64_t frame) const;
  std::vector<StateEstimate> window_states() const;

  // P1 Alg. 2 line 1: frame 0's NavState and Bias with the prior N(0, P0) on their error.
  void start(double t, const manifold::NavState& x0, const Vec6& bias0, const Mat15& P0,
             const std::vector<TimedImuSample>& imu);
  // Propagation: NavState_k, Bias_k predicted by the IMU since the previous frame, and the IMU residual
  // (k-1, k). Returns the interval's longest stretch without a sample.
  double propagate(double t, const std::vector<TimedImuSample>& imu);
  // The frame's observations appended to their tracks.
  void record_observations(const std::vector<FrameObservation>& observations);

  // Vision with landmark variables (running_cost_vision.cpp).
  cost::ResidualId add_reprojection(std::int64_t landmark, const Track& track, TrackObservation& obs);
  // Triangulates a track from its views in window states and adds it as a landmark variable with its
  // reprojections; otherwise the gate it failed (too few views or frames, parallax, depth, reprojection error).
  models::TriangulationStatus try_add_landmark(std::int64_t landmark, Track& track);
  // Chi-square gating of the newest frame's reprojections to landmark variables; returns how many it removed.
  int gate_reprojections(FrameResult& result);
  // The reprojections' whitened squared norms and rows: the newest frame's, or (every_view) all of each track.
  void measure_reprojections(FrameResult& result, bool every_view) const;
  void drop_visual_residuals(std::int64_t frame);

  // The step (running_cost_update.cpp): one GN (or LM) step or steps until converged; the policy's gate removes
  // outliers and, if it removed any, the update is solved again. Returns the iterations.
  int update(FrameResult& result, LandmarkPolicy& policy);
  // End of the stream: GN until converged on the window (batch: the whole run).
  int finalize();
  // A rank deficiency in the user's terms: "landmark 42 (seen by frames 7-9)", "the state of frame 12 (t = 4.00 s)".
  std::string describe_rank_deficiency(const solve::RankDeficientError& e) const;

  // Marginalization (running_cost_marginalize.cpp): the frames' states with the landmarks no other window state
  // observes (P1 Alg. 4); landmark variables alone.
  void marginalize_frames(const std::vector<std::int64_t>& frames);
  void marginalize_landmarks(const std::vector<std::int64_t>& landmarks);
  // P1 Alg. 2 lines 24-25: the frame's NavState becomes a pose-only clone (running_cost_clones.cpp).
  void make_pose_clone(std::int64_t frame);

  // The newest state, its covariance and the counts; throws EstimatorFailure on divergence.
  FrameResult finish(FrameResult result, std::chrono::steady_clock::time_point start);

 private:
  std::string describe_variable(cost::VariableId id) const;
  int drop_undetermined_landmarks(const std::vector<cost::VariableId>& variables);
  void marginalize_variables(const std::vector<cost::VariableId>& ids);
  // What every marginalization takes from the settings (FEJ, the prior's Jacobian).
  solve::MarginalizationOptions marginalization_options() const;
  // Landmarks left with fewer than 4 reprojection rows: removed, or marginalized when a prior holds them and
  // no view is left. All of them, or only those given (the ones that just lost views).
  void remove_weak_landmarks();
  void remove_weak_landmarks(const std::vector<std::int64_t>& landmarks);
  void remove_weak_landmark(std::int64_t landmark, Track& track, std::vector<std::int64_t>& to_marginalize);
  void forget_frames(const std::vector<std::int64_t>& frames);
  // Before `leaving` is marginalized: re-anchors the inverse-depth landmarks anchored in a leaving state and seen
  // by a staying one, where the landmark is in no other residual than its reprojections (running_cost_reanchor.cpp).
  void reanchor_landmarks(const std::set<std::int64_t>& leaving);
  // settings.delayed_marginalization (running_cost_delayed_marginalization.cpp): whether the leaving states are
  // better kept linearized for a frame than marginalized now, and keeping them so.
  bool delaying_pays(const std::vector<cost::VariableId>& states,
                     const std::vector<cost::VariableId>& leaving_landmarks) const;
  void keep_linearized(const std::vector<cost::VariableId>& states);
  // settings.kept_poses_s (running_cost_kept_poses.cpp): whether it applies; of the departing frames, those
  // that stay as poses; and the move that makes a frame's NavState a Pose, adding its velocity and bias to the
  // variables to marginalize.
  bool keeps_poses() const;
  std::set<std::int64_t> kept_poses(const std::vector<std::int64_t>& departures) const;
  void keep_pose(std::int64_t frame, std::vector<cost::VariableId>& to_marginalize);
  // Before `leaving` is marginalized, with settings.drop_shared_observations: removes the leaving states'
  // reprojection residuals of the landmarks a staying state also observes (running_cost_drop_shared.cpp).
  void drop_shared_observations(const std::set<std::int64_t>& leaving);
  int landmarks_in_priors();  // landmark variables held by marginalization priors (running_cost_drop_shared.cpp)
  int reintegrate_moved_intervals();  // running_cost_imu.cpp

  EngineSettings settings_;
  cost::LossFunction loss_;                  // of the reprojection residuals (robust_loss, robust_scale)
  models::TriangulationGate triangulation_;  // new landmarks' gate (min_parallax_deg, depths, max_triangulation_px)
  cost::Problem problem_;
  solve::Solver solver_;
  solve::IncrementalSolver incremental_;  // batch's per-frame step with relinearize_threshold > 0
  std::deque<WindowState> window_;
  std::map<std::int64_t, Track> tracks_;
  std::int64_t frame_ = -1;
  double t_ = 0.0;
  double t_previous_ = 0.0;
  TimedImuSample last_imu_;
  bool have_imu_ = false;
  int frames_without_landmarks_ = 0;
  int tracks_refused_while_lost_ = 0;  // over the current stretch of frames_without_landmarks_
  int tracks_in_frame_ = 0;  // observations of the newest frame (record_observations)
  std::map<std::int64_t, cost::ResidualId> imu_residuals_;  // end frame of the interval -> its IMU residual
  int reintegrations_ = 0;
  std::vector<cost::VariableId> linearized_states_;  // left the window, kept with frozen residuals for a frame
  std::vector<cost::ResidualId> marginalization_priors_;  // the priors marginalize_variables added (some gone since)
};

}  // namespace slamlens::estimators
