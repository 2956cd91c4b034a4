#pragma once
// The one engine behind every preset (DESIGN.md Sec. 1; P1 Sec. IV-V): a running cost (running_cost.hpp) and two
// policies (policies.hpp) chosen by the settings `landmarks` and `marginalize` (policy_registry.cpp). Per frame
// it applies P1's moves in the order Engine::process_frame (engine.cpp) shows:
//
//   1. propagate: add NavState_k, Bias_k predicted by the IMU, and the preintegrated IMU residual (k-1, k);
//   2. add vision: the landmark policy adds the frame's observations (State: reprojections to landmark variables,
//      triangulating new ones; Msckf: its pose clone, then the tracks that ended or whose clone is about to be
//      dropped; Smart: after step 3, each observed track's smart residual rebuilt over the states that stay);
//   3. marginalize the states the marginalization policy lets go before the step, so that with a window of one
//      this is exactly the EKF: propagation = marginalization of x_{k-1}, update = GN (P1 Thm 5.1-5.3);
//   4. step: one GN (or LM) step, or steps until converged; chi-square gating removes outliers and re-solves;
//   5. Msckf: marginalize the used landmarks (the MSCKF update, P1 Thm 5.5), then the dropped clones (P1 Alg. 2);
//   6. report the newest state with its 15x15 covariance (order dtheta, dv, dp, db_g, db_a in the engine's chart).
#include <chrono>
#include <memory>
#include <vector>

#include "slamlens/estimators/policies.hpp"
#include "slamlens/estimators/running_cost.hpp"

namespace slamlens::estimators {

class Engine {
 public:
  explicit Engine(const EngineSettings& settings);  // validated; settings() is what it uses (as_used)

  // Frame 0: NavState x0 and biases with the Gaussian prior N(0, P0) on their error (engine chart).
  FrameResult initialize(double t, const manifold::NavState& x0, const Vec6& bias0, const Mat15& P0,
                         const std::vector<TimedImuSample>& imu, const std::vector<FrameObservation>& observations);
  // Every further frame: the IMU samples since the previous frame and this frame's observations.
  FrameResult process_frame(double t, const std::vector<TimedImuSample>& imu,
                            const std::vector<FrameObservation>& observations);

  // The states in the window now (for batch: every frame, smoothed).
  std::vector<StateEstimate> window_states() const { return cost_.window_states(); }
  // End of the stream: Gauss-Newton until converged on what the window holds (batch: the full smoothing
  // problem, which per frame only took one step). Returns the iterations taken.
  int finalize() { return cost_.finalize(); }
  const EngineSettings& settings() const { return cost_.settings(); }
  const cost::Problem& problem() const { return cost_.problem(); }
  // IMU intervals re-preintegrated so far (settings.reintegrate_gyro / reintegrate_accel).
  int reintegrations() const { return cost_.reintegrations(); }

 private:
  RunningCost cost_;
  std::unique_ptr<LandmarkPolicy> landmarks_;
  std::unique_ptr<MarginalizationPolicy> marginalization_;
};

}  // namespace slamlens::estimators
