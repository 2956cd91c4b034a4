// Landmark policy State (ekf, iekf, swf, okvis, fls, batch): a landmark is a variable of the running cost from
// its first successful triangulation until it is marginalized -- with the last window state observing it, or
// with its anchor (inverse depth, unless re-anchored). The frame's reprojections go in before the leaving states
// are marginalized, so that with a window of one the step is the EKF update (P1 Thm 5.1-5.3).
#include "slamlens/estimators/policies.hpp"

namespace slamlens::estimators {

namespace {

class StateLandmarks final : public LandmarkPolicy {
 public:
  // Each observation of the frame: a reprojection to its landmark variable, or, for a track not yet in the cost,
  // a triangulation attempt over its views in the window (min_landmark_frames of them).
  void add_vision(RunningCost& cost, const std::vector<FrameObservation>& observations, const Departures&,
                  FrameResult& result) override {
    for (const FrameObservation& o : observations) {
      auto it = cost.tracks().find(o.landmark);
      if (it == cost.tracks().end()) continue;
      Track& track = it->second;
      if (track.in_problem) {
        if (cost.add_reprojection(o.landmark, track, track.observations.back()) >= 0) ++result.landmarks_used;
      } else {
        const models::TriangulationStatus status = cost.try_add_landmark(o.landmark, track);
        if (status == models::TriangulationStatus::Ok) {
          ++result.landmarks_used;
        } else if (status == models::TriangulationStatus::LowParallax) {
          ++result.tracks_low_parallax;
        } else if (models::views_disagree(status)) {
          ++result.tracks_refused;
          // A point behind a camera or off the pixel gate: one of the views is a wrong match (or the window's
          // poses are wrong). Kept, it would fail every later attempt, so the track starts again from this
          // frame's view. Out of the depth range only, every view may be right (a point nearer or farther than
          // the configured range): kept.
          if (status != models::TriangulationStatus::DepthOutOfRange) {
            track.observations.erase(track.observations.begin(), track.observations.end() - 1);
          }
        }
      }
    }
  }
};

}  // namespace

std::unique_ptr<LandmarkPolicy> make_state_landmarks() { return std::make_unique<StateLandmarks>(); }

}  // namespace slamlens::estimators
