// Marginalization policy Oldest (ekf, iekf, swf, fls, ri-fls, fej-fls): the states beyond `window`, or older than
// `horizon_s`, leave before the step, oldest first. With a window of one, propagation then update is the EKF
// (P1 Thm 5.1-5.3).
#include "slamlens/estimators/policies.hpp"

namespace slamlens::estimators {

namespace {

class OldestFirst final : public MarginalizationPolicy {
 public:
  Departures departures(const RunningCost& cost) const override {
    const EngineSettings& settings = cost.settings();
    const std::deque<WindowState>& window = cost.window();
    std::vector<std::int64_t> leaving;
    if (settings.horizon_s > 0.0) {
      // GTSAM's fixed-lag smoothers (and P2's RI-FLS built on them) update first and then marginalize the
      // states older than the lag: a state leaves after the update of the first frame more than horizon_s after
      // it. Deferred to before the next update, that marginalization happens at the same estimate.
      const double now = settings.horizon_after_update ? cost.t_previous() : cost.t();
      for (const WindowState& w : window) {
        if (w.t < now - settings.horizon_s - 1e-9) leaving.push_back(w.frame);
      }
    } else {
      const std::size_t n = static_cast<std::size_t>(settings.window);
      for (std::size_t i = 0; i + n < window.size(); ++i) leaving.push_back(window[i].frame);
    }
    Departures d;
    d.before_update.push_back(leaving);
    return d;
  }
};

}  // namespace

std::unique_ptr<MarginalizationPolicy> make_oldest_first() { return std::make_unique<OldestFirst>(); }

}  // namespace slamlens::estimators
