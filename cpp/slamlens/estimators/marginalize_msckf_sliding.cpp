// Marginalization policy MsckfSliding (fej-msckf; OpenVINS's MSCKF, Geneva et al. 2020): once more than `window`
// clones are held, the oldest leaves (window_policy.hpp), one per frame -- after the step that used the tracks it
// saw, so a track is used when it is lost or reaches the oldest clone.
#include "slamlens/estimators/policies.hpp"
#include "slamlens/estimators/window_policy.hpp"

namespace slamlens::estimators {

namespace {

class MsckfSliding final : public MarginalizationPolicy {
 public:
  Departures departures(const RunningCost& cost) const override {
    const std::size_t max_clones = static_cast<std::size_t>(cost.settings().window);
    return after_update(cost, sliding_clones_to_drop(cost.window().size(), max_clones));
  }
};

}  // namespace

std::unique_ptr<MarginalizationPolicy> make_msckf_sliding() { return std::make_unique<MsckfSliding>(); }

}  // namespace slamlens::estimators
