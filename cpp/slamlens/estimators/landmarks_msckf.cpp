// Landmark policy Msckf (msckf, imsckf, fej-msckf; P1 Alg. 2 / 9): observations are buffered in their tracks; a
// track enters the running cost when it ends or a clone observing it is about to be dropped, is used in that
// frame's step and then marginalized (the MSCKF update, P1 Thm 5.5), before the dropped clones are.
#include <set>

#include "slamlens/estimators/policies.hpp"

namespace slamlens::estimators {

namespace {

class MsckfTracks final : public LandmarkPolicy {
 public:
  void add_vision(RunningCost& cost, const std::vector<FrameObservation>&, const Departures& leaving,
                  FrameResult& result) override {
    // P1 Alg. 2 lines 24-25: the previous IMU state keeps its pose only (its velocity and bias marginalized
    // with the IMU residual to x_k: the propagation) before this frame's update (running_cost_clones.cpp).
    if (cost.settings().clones == Clones::Pose) cost.make_pose_clone(cost.frame() - 1);
    used_ = add_tracks(cost, leaving.after_update, result);
  }

  // Every view of a used track, its point fitted to them.
  void measure_visual_terms(const RunningCost& cost, FrameResult& result) const override {
    cost.measure_reprojections(result, /*every_view=*/true);
  }

  void after_update(RunningCost& cost, const Departures& leaving) override {
    cost.marginalize_landmarks(used_);
    cost.marginalize_frames(leaving.after_update);
  }

 private:
  // P1 Alg. 2 lines 11-16: the tracks to use now are those not observed in the newest frame (S_z,2) and those
  // seen by a clone about to be dropped (S_z,1). Returns the landmarks added to the cost.
  static std::vector<std::int64_t> add_tracks(RunningCost& cost, const std::vector<std::int64_t>& dropped_clones,
                                              FrameResult& result) {
    const std::set<std::int64_t> dropping(dropped_clones.begin(), dropped_clones.end());
    std::vector<std::int64_t> used;
    std::vector<std::int64_t> finished;
    for (auto& [landmark, track] : cost.tracks()) {
      const bool lost = track.last_seen < cost.frame();
      bool seen_by_dropped = false;
      for (const TrackObservation& o : track.observations) seen_by_dropped |= dropping.count(o.frame) > 0;
      if (!lost && !seen_by_dropped) continue;
      // A track seen from one clone only carries no information on the poses (its stereo rows fix the point
      // alone): an MSCKF uses matured tracks, seen from at least two clones.
      std::set<std::int64_t> clones;
      for (const TrackObservation& o : track.observations) {
        if (cost.in_window(o.frame)) clones.insert(o.frame);
      }
      const models::TriangulationStatus status =
          clones.size() >= 2 ? cost.try_add_landmark(landmark, track) : models::TriangulationStatus::TooFewViews;
      if (status == models::TriangulationStatus::Ok) {
        used.push_back(landmark);
        ++result.landmarks_used;
      } else if (status == models::TriangulationStatus::LowParallax) {
        ++result.tracks_low_parallax;
      }
      if (status != models::TriangulationStatus::Ok && lost) {
        finished.push_back(landmark);
        if (models::views_disagree(status)) ++result.tracks_refused;
      }
    }
    for (std::int64_t landmark : finished) cost.tracks().erase(landmark);
    return used;
  }

  std::vector<std::int64_t> used_;  // the tracks this frame's step used, marginalized after it
};

}  // namespace

std::unique_ptr<LandmarkPolicy> make_msckf_tracks() { return std::make_unique<MsckfTracks>(); }

}  // namespace slamlens::estimators
