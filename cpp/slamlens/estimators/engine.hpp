#pragma once
// The one engine behind every preset (DESIGN.md Sec. 1; P1 Sec. IV-V). Per frame it applies the four moves --
// add variables, add residuals, Gauss-Newton step(s), marginalization step -- in the order the policy asks:
//
//   1. add NavState_k, Bias_k predicted by the IMU, and the preintegrated IMU residual (k-1, k);
//   2. add the frame's reprojection residuals (policy State: to landmark variables, triangulating new ones;
//      policy Msckf: buffer them, and bring in the tracks that ended or whose clones are about to be dropped);
//   3. State policies: marginalize the states that leave the window *before* the update, so that with a window
//      of one this is exactly the EKF: propagation = marginalization of x_{k-1}, update = GN (P1 Thm 5.1-5.3);
//   4. one GN (or LM) step, or steps until converged; chi-square gating removes outliers and re-solves;
//   5. Msckf: marginalize the used landmarks (the MSCKF update, P1 Thm 5.5), then drop clones (P1 Alg. 2);
//      Smart (engine_smart.cpp): no landmark variables; each observed track's smart residual is rebuilt with the
//      new observation after the leaving states are marginalized (with the smart residuals on them);
//   6. report the newest state with its 15x15 covariance (order dtheta, dv, dp, db_g, db_a in the engine's chart).
//
// MSCKF clones (settings.clones): `pose` (msckf/imsckf presets) is P1's -- after frame k's update, when
// x_{k+1} has been added, NavState_k is split into Pose_k + Velocity_k and Velocity_k, Bias_k are marginalized
// (engine_msckf.cpp); `full` keeps each clone's velocity and bias, tied by the IMU residuals (a superset).
// An IMU interval is re-preintegrated when its bias estimate moves far from the linearization (engine_imu.cpp).
#include <array>
#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "slamlens/cost/problem.hpp"
#include "slamlens/estimators/engine_settings.hpp"
#include "slamlens/estimators/imu_interval.hpp"
#include "slamlens/manifold/nav_state.hpp"
#include "slamlens/solve/errors.hpp"
#include "slamlens/models/triangulation.hpp"
#include "slamlens/solve/solver.hpp"

namespace slamlens::estimators {

// One landmark seen in a frame: its pixel in each camera that sees it (0 = left, 1 = right, ...; any subset,
// e.g. the right camera only), the cameras in EngineSettings::cameras order.
struct FrameObservation {
  std::int64_t landmark = 0;
  std::array<Vec2, models::kMaxCameras> uv{};
  std::array<bool, models::kMaxCameras> seen{};
};

struct StateEstimate {
  std::int64_t frame = 0;
  double t = 0.0;
  manifold::NavState x;
  Vec6 bias = Vec6::Zero();  // (b_g, b_a)
  bool pose_only = false;    // a pose-only MSCKF clone: x.v and bias are not estimated (reported as zero)
};

struct FrameResult {
  StateEstimate state;
  Mat15 covariance = Mat15::Zero();  // of (NavState_k, Bias_k), tangent order (dtheta, dv, dp, db_g, db_a)
  int landmarks_used = 0;      // reprojection residuals of this frame kept after gating (Msckf: used tracks)
  int landmarks_rejected = 0;  // removed by chi-square gating
  int landmarks_in_window = 0;
  int landmarks_in_priors = 0;  // landmark variables some linear prior touches (they leave the 3x3 Schur blocks)
  int states_in_window = 0;
  int iterations = 0;
  int reintegrations = 0;      // IMU intervals re-preintegrated in this frame (moved bias estimates)
  int landmarks_undetermined = 0;  // landmarks dropped because the residuals left no longer determined them
  // The frame's visual terms after the update: sum of their whitened squared norms (before any robust loss) and
  // their rows (State: this frame's reprojections; Msckf: every view of the used tracks; Smart: the residuals
  // of the tracks this frame extends). The self-assessment of slamlens.estimators.health tests them.
  double visual_chi2 = 0.0;
  int visual_dof = 0;
  double imu_gap_s = 0.0;      // longest stretch of this frame's IMU interval without a sample
  double seconds = 0.0;        // back-end time of this frame
};

// Raised when the estimate cannot go on: singular system, divergence, no landmarks for too long.
class EstimatorFailure : public std::runtime_error {
 public:
  EstimatorFailure(std::int64_t frame, double t, const std::string& reason)
      : std::runtime_error("frame " + std::to_string(frame) + " (t = " + std::to_string(t) + " s): " + reason),
        frame_(frame),
        reason_(reason) {}
  std::int64_t frame() const { return frame_; }
  const std::string& reason() const { return reason_; }

 private:
  std::int64_t frame_;
  std::string reason_;
};

class Engine {
 public:
  explicit Engine(const EngineSettings& settings);  // validated; settings() is what it uses (as_used)
  Engine(const Engine&) = delete;  // owns a Problem (unique residual blocks)
  Engine& operator=(const Engine&) = delete;

  // Frame 0: NavState x0 and biases with the Gaussian prior N(0, P0) on their error (engine chart).
  FrameResult initialize(double t, const manifold::NavState& x0, const Vec6& bias0, const Mat15& P0,
                         const std::vector<TimedImuSample>& imu, const std::vector<FrameObservation>& observations);
  // Every further frame: the IMU samples since the previous frame and this frame's observations.
  FrameResult process_frame(double t, const std::vector<TimedImuSample>& imu,
                            const std::vector<FrameObservation>& observations);

  // The states in the window now (for batch: every frame, smoothed).
  std::vector<StateEstimate> window_states() const;
  // End of the stream: Gauss-Newton until converged on what the window holds (batch: the full smoothing
  // problem, which per frame only took one step). Returns the iterations taken.
  int finalize();
  const EngineSettings& settings() const { return settings_; }
  const cost::Problem& problem() const { return problem_; }
  // IMU intervals re-preintegrated so far (settings.reintegrate_gyro / reintegrate_accel).
  int reintegrations() const { return reintegrations_; }

 private:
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
    std::int64_t anchor = -1;  // anchor state of an inverse-depth landmark
    cost::ResidualId smart = -1;  // policy Smart: the track's smart residual
  };

  static cost::VariableId nav_id(std::int64_t frame) { return 2 * frame; }
  static cost::VariableId bias_id(std::int64_t frame) { return 2 * frame + 1; }
  static constexpr cost::VariableId kLandmarkBase = cost::VariableId(1) << 50;
  static cost::VariableId landmark_variable(std::int64_t landmark) { return kLandmarkBase + landmark; }
  // A pose-only clone's variables (the velocity only while it is being marginalized).
  static constexpr cost::VariableId kCloneBase = cost::VariableId(1) << 48;
  static cost::VariableId pose_id(std::int64_t frame) { return kCloneBase + 2 * frame; }
  static cost::VariableId velocity_id(std::int64_t frame) { return kCloneBase + 2 * frame + 1; }
  // The variable holding the frame's body pose: its NavState, or its Pose once it is a pose-only clone.
  cost::VariableId body_id(std::int64_t frame) const;
  cost::VariableKind body_kind(std::int64_t frame) const;
  manifold::Pose body_pose(std::int64_t frame) const;

  manifold::NavState nav_value(std::int64_t frame) const;
  Vec6 bias_value(std::int64_t frame) const;
  bool in_window(std::int64_t frame) const;
  // Whether the estimator uses camera c's pixels (all cameras, or only camera 0 with settings.stereo off).
  bool uses_camera(int c) const { return c < static_cast<int>(settings_.cameras.size()) && (c == 0 || settings_.stereo); }
  bool uses_any_camera(const FrameObservation& o) const;

  double add_state(double t, const std::vector<TimedImuSample>& imu);  // returns the interval's longest gap
  void record_observations(const std::vector<FrameObservation>& observations);
  void add_visual_residuals_state_policy(const std::vector<FrameObservation>& observations, FrameResult& result);
  std::vector<std::int64_t> add_msckf_tracks(const std::vector<std::int64_t>& dropped_clones, FrameResult& result);
  models::TriangulationStatus try_add_landmark(std::int64_t landmark, Track& track);
  cost::ResidualId add_reprojection(std::int64_t landmark, const Track& track, TrackObservation& obs);
  void make_pose_clone(std::int64_t frame);
  int reintegrate_moved_intervals();
  int update(FrameResult& result);
  int gate_outliers(FrameResult& result);
  int drop_undetermined_landmarks(const std::vector<cost::VariableId>& variables);
  void measure_visual_terms(FrameResult& result) const;
  // A variable in the user's terms: "landmark 42 (seen by frames 7-9)", "the state of frame 12 (t = 4.00 s)".
  std::string describe_variable(cost::VariableId id) const;
  std::string describe_rank_deficiency(const solve::RankDeficientError& e) const;
  std::vector<std::int64_t> frames_leaving_before_update() const;
  void apply_okvis_policy();
  void marginalize_frames(const std::vector<std::int64_t>& frames);
  // Before `leaving` is marginalized: re-anchors the inverse-depth landmarks anchored in a leaving state and seen
  // by a staying one, where the landmark is in no other residual than its reprojections (engine_reanchor.cpp).
  void reanchor_landmarks(const std::set<std::int64_t>& leaving);
  // Before `leaving` is marginalized, with settings.drop_shared_observations: removes the leaving states'
  // reprojection residuals of the landmarks a staying state also observes (engine_drop_shared.cpp).
  void drop_shared_observations(const std::set<std::int64_t>& leaving);
  int landmarks_in_priors();  // landmark variables held by marginalization priors (engine_drop_shared.cpp)
  void marginalize_landmarks(const std::vector<std::int64_t>& landmarks);
  void marginalize_variables(const std::vector<cost::VariableId>& ids);
  // What every marginalization of this engine takes from the settings (FEJ, the prior's Jacobian).
  solve::MarginalizationOptions marginalization_options() const;
  void drop_visual_residuals(std::int64_t frame);
  void remove_weak_landmarks();
  void forget_frames(const std::vector<std::int64_t>& frames);
  FrameResult finish(FrameResult result, std::chrono::steady_clock::time_point start);
  // Policy Smart (engine_smart.cpp).
  void marginalize_frames_with_smart_tracks(const std::vector<std::int64_t>& frames);
  void add_smart_residuals(const std::vector<FrameObservation>& observations, FrameResult& result);
  bool rebuild_smart_residual(Track& track, bool extends);
  int gate_smart_outliers(FrameResult& result);

  EngineSettings settings_;
  cost::LossFunction loss_;                 // of the reprojection residuals (robust_loss, robust_scale)
  models::TriangulationGate triangulation_;  // new landmarks' gate (min_parallax_deg, depths, max_triangulation_px)
  cost::Problem problem_;
  solve::Solver solver_;
  std::deque<WindowState> window_;
  std::map<std::int64_t, Track> tracks_;
  std::int64_t frame_ = -1;
  double t_ = 0.0;
  double t_previous_ = 0.0;  // the previous frame's time (horizon_after_update)
  TimedImuSample last_imu_;
  bool have_imu_ = false;
  int frames_without_landmarks_ = 0;
  std::map<std::int64_t, cost::ResidualId> imu_residuals_;  // end frame of the interval -> its IMU residual
  int reintegrations_ = 0;
  std::vector<cost::ResidualId> marginalization_priors_;  // the priors marginalize_variables added (some gone since)
  std::vector<std::int64_t> smart_extended_;  // policy Smart: tracks whose residual took this frame's observation
};

}  // namespace slamlens::estimators
