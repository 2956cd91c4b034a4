// Marginalization policy MsckfThird (msckf, imsckf; P1 Alg. 2 line 12): when the clones reach `window`, every
// third clone from the second oldest is dropped (window_policy.hpp) -- after the step that used the tracks it saw.
#include "slamlens/estimators/policies.hpp"
#include "slamlens/estimators/window_policy.hpp"

namespace slamlens::estimators {

namespace {

class MsckfThird final : public MarginalizationPolicy {
 public:
  Departures departures(const RunningCost& cost) const override {
    const std::size_t max_clones = static_cast<std::size_t>(cost.settings().window);
    return after_update(cost, msckf_clones_to_drop(cost.window().size(), max_clones));
  }
};

}  // namespace

std::unique_ptr<MarginalizationPolicy> make_msckf_third() { return std::make_unique<MsckfThird>(); }

}  // namespace slamlens::estimators
