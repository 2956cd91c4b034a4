#pragma once
// The engine's two policies (DESIGN.md Sec. 1), each an object with one interface:
//   - a landmark policy (setting `landmarks`): how the frame's observations enter the running cost (landmark
//     variables, MSCKF tracks, smart residuals), what leaves with a state, how its residuals are gated;
//   - a marginalization policy (setting `marginalize`): which states leave this frame, before or after the step.
// Engine::process_frame (engine.cpp) calls them in P1's order of moves. A new policy is a class in its own file
// (landmarks_*.cpp, marginalize_*.cpp) and a line in policy_registry.cpp.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "slamlens/estimators/running_cost.hpp"

namespace slamlens::estimators {

// The states that leave in one frame.
struct Departures {
  std::vector<std::int64_t> drop_vision;  // frames whose visual residuals are dropped before they leave (OKVIS)
  std::vector<std::vector<std::int64_t>> before_update;  // marginalized before the step, group after group
  std::vector<std::int64_t> after_update;  // marginalized after it (the MSCKF's dropped clones)
};

// The window entries at `indices` (0 = oldest) leaving after the step: the MSCKF's dropped clones.
inline Departures after_update(const RunningCost& cost, const std::vector<std::size_t>& indices) {
  Departures d;
  for (std::size_t i : indices) d.after_update.push_back(cost.window()[i].frame);
  return d;
}

class MarginalizationPolicy {
 public:
  virtual ~MarginalizationPolicy() = default;
  // After the frame's observations are recorded (OKVIS: is the new frame a keyframe?).
  virtual void observe(RunningCost& /*cost*/, const std::vector<FrameObservation>& /*observations*/) {}
  virtual Departures departures(const RunningCost& cost) const = 0;
};

class LandmarkPolicy {
 public:
  virtual ~LandmarkPolicy() = default;
  // The frame's visual residuals that go in before the departing states are marginalized (so that they take
  // part in the marginalization: with a window of one, the EKF update).
  virtual void add_vision(RunningCost& /*cost*/, const std::vector<FrameObservation>& /*observations*/,
                          const Departures& /*leaving*/, FrameResult& /*result*/) {}
  // Marginalizes `frames` with what this policy ties to them.
  virtual void marginalize(RunningCost& cost, const std::vector<std::int64_t>& frames) {
    cost.marginalize_frames(frames);
  }
  // The frame's visual residuals that go in once the departing states have left.
  virtual void add_vision_after_marginalization(RunningCost& /*cost*/,
                                                const std::vector<FrameObservation>& /*observations*/,
                                                FrameResult& /*result*/) {}
  // Chi-square gating of the newest frame's visual residuals after a step; returns how many were removed.
  virtual int gate_outliers(RunningCost& cost, FrameResult& result) { return cost.gate_reprojections(result); }
  // FrameResult::visual_chi2 and visual_dof after the step.
  virtual void measure_visual_terms(const RunningCost& cost, FrameResult& result) const {
    cost.measure_reprojections(result, /*every_view=*/false);
  }
  // After the step.
  virtual void after_update(RunningCost& /*cost*/, const Departures& /*leaving*/) {}
};

// policy_registry.cpp: the policy each value of the settings names.
std::unique_ptr<LandmarkPolicy> make_landmark_policy(Landmarks landmarks);
std::unique_ptr<MarginalizationPolicy> make_marginalization_policy(Marginalize marginalize);

}  // namespace slamlens::estimators
