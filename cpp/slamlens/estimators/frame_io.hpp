#pragma once
// What the engine takes and returns per frame: the frame's observations, the newest state with its covariance
// and the frame's counts, and the failure that ends a run.
#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "slamlens/manifold/nav_state.hpp"
#include "slamlens/models/camera.hpp"
#include "slamlens/solve/incremental_stats.hpp"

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
  // Landmark variables some marginalization prior touches (they leave the 3x3 Schur blocks); the frozen residuals
  // of a delayed marginalization, each on one landmark, leave them in their blocks and are not counted.
  int landmarks_in_priors = 0;
  int states_in_window = 0;
  int iterations = 0;
  int reintegrations = 0;      // IMU intervals re-preintegrated in this frame (moved bias estimates)
  int landmarks_undetermined = 0;  // landmarks dropped because the residuals left no longer determined them
  // Tracks whose views disagree with one point (models::views_disagree: a point behind a camera, out of the depth
  // range or off the triangulation's pixel gate): outliers caught before the chi-square gate sees them, or poses
  // gone wrong. Msckf: ended tracks never
  // used; State: new tracks, restarted from their newest view; Smart: new tracks, tried again next frame.
  int tracks_refused = 0;
  // Tracks this frame tried to triangulate that fell short of the parallax gate only: their views are there but
  // the baseline is not (a hover, a stand-still, a distant scene). A frame where they are most of its tracks is
  // not one "without landmarks" for max_frames_without_landmarks: its images carry no translation yet.
  int tracks_low_parallax = 0;
  // The frame's visual terms after the update: sum of their whitened squared norms (before any robust loss) and
  // their rows (State: this frame's reprojections; Msckf: every view of the used tracks; Smart: the residuals
  // of the tracks this frame extends). The self-assessment of slamlens.estimators.health tests them.
  double visual_chi2 = 0.0;
  int visual_dof = 0;
  double imu_gap_s = 0.0;      // longest stretch of this frame's IMU interval without a sample
  double seconds = 0.0;        // back-end time of this frame
  solve::IncrementalStepStats incremental;  // batch's incremental steps of this frame, summed (else zero)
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

}  // namespace slamlens::estimators
