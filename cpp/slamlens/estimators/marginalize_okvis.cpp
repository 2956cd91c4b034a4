// Marginalization policy Okvis (Leutenegger et al. 2015): an IMU window of `window` states and a keyframe window
// of `keyframes`. A state leaving the IMU window keeps its place only if it is a keyframe; a non-keyframe's
// visual terms are dropped and its state marginalized (the IMU chain through it becomes a prior). When more than
// `keyframes` keyframes are left outside the IMU window, the oldest are marginalized with their landmarks.
#include <set>

#include "slamlens/estimators/policies.hpp"
#include "slamlens/estimators/window_policy.hpp"

namespace slamlens::estimators {

namespace {

class OkvisWindows final : public MarginalizationPolicy {
 public:
  // The new frame is a keyframe when few of its landmarks are seen by a current keyframe (window_policy.hpp).
  void observe(RunningCost& cost, const std::vector<FrameObservation>& observations) override {
    std::set<std::int64_t> keyframes;
    for (const WindowState& w : cost.window()) {
      if (w.keyframe && w.frame != cost.frame()) keyframes.insert(w.frame);
    }
    std::size_t shared_with_keyframes = 0;
    for (const FrameObservation& o : observations) {
      if (!cost.uses_any_camera(o)) continue;
      for (const TrackObservation& seen : cost.tracks().at(o.landmark).observations) {
        if (keyframes.count(seen.frame)) {
          ++shared_with_keyframes;
          break;
        }
      }
    }
    cost.set_newest_keyframe(is_new_keyframe(observations.size(), shared_with_keyframes));
  }

  Departures departures(const RunningCost& cost) const override {
    const std::deque<WindowState>& window = cost.window();
    const std::size_t imu_window = static_cast<std::size_t>(cost.settings().window);
    Departures d;
    std::vector<std::int64_t> keyframes_outside;
    for (std::size_t i = 0; i + imu_window < window.size(); ++i) {
      (window[i].keyframe ? keyframes_outside : d.drop_vision).push_back(window[i].frame);
    }
    const std::size_t keep = static_cast<std::size_t>(cost.settings().keyframes);
    const std::size_t extra = keyframes_outside.size() > keep ? keyframes_outside.size() - keep : 0;
    d.before_update = {d.drop_vision, {keyframes_outside.begin(), keyframes_outside.begin() + extra}};
    return d;
  }
};

}  // namespace

std::unique_ptr<MarginalizationPolicy> make_okvis_windows() { return std::make_unique<OkvisWindows>(); }

}  // namespace slamlens::estimators
