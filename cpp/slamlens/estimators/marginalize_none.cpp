// Marginalization policy None (batch): nothing leaves; the run ends with Gauss-Newton on every state
// (Engine::finalize).
#include "slamlens/estimators/policies.hpp"

namespace slamlens::estimators {

namespace {

class KeepEverything final : public MarginalizationPolicy {
 public:
  Departures departures(const RunningCost&) const override { return {}; }
};

}  // namespace

std::unique_ptr<MarginalizationPolicy> make_keep_everything() { return std::make_unique<KeepEverything>(); }

}  // namespace slamlens::estimators
