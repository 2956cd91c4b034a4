// The policy registry (policy_registry.cpp): every choice the schema offers for `landmarks` and `marginalize`
// names a policy of its own, a value without one cannot be constructed, and each marginalization policy lets
// go the states its documentation says.
#include <doctest/doctest.h>

#include <set>
#include <string>
#include <typeinfo>

#include "slamlens/estimators/policies.hpp"
#include "slamlens/estimators/settings_schema.hpp"
#include "refusal.hpp"

using namespace slamlens;
using namespace slamlens::estimators;

namespace {

EngineSettings with_choice(const std::string& setting, const std::string& choice) {
  EngineSettings s;
  const SettingSpec& spec = setting_spec(setting);
  spec.put(s, parse_setting(spec, choice));
  return s;
}

// A running cost holding frames 0..n-1 (0.1 s apart, at rest), none a keyframe but frame 0.
void fill(RunningCost& cost, int n) {
  const manifold::NavState x0{Mat3::Identity(), Vec3::Zero(), Vec3::Zero()};
  const Vec3 at_rest(0.0, 0.0, 9.81);
  cost.start(0.0, x0, Vec6::Zero(), 1e-4 * Mat15::Identity(), {{0.0, Vec3::Zero(), at_rest}});
  for (int k = 1; k < n; ++k) cost.propagate(0.1 * k, {{0.1 * k, Vec3::Zero(), at_rest}});
}

EngineSettings sensors(EngineSettings s) {
  s.imu_noise = {1.7e-4, 2e-3, 1.9e-5, 3e-3};
  return s;
}

}  // namespace

// How many distinct policy classes the setting's choices construct (`make` from the settings with that choice).
template <class Make>
std::size_t distinct_policies(const std::string& setting, Make make) {
  std::set<std::string> classes;
  for (const std::string& choice : setting_spec(setting).choices) {
    CAPTURE(choice);
    const auto policy = make(with_choice(setting, choice));
    REQUIRE(policy != nullptr);
    classes.insert(typeid(*policy).name());
  }
  return classes.size();
}

TEST_CASE("every landmarks and marginalize choice of the schema names a policy of its own") {
  CHECK(distinct_policies("landmarks", [](const EngineSettings& s) { return make_landmark_policy(s.landmarks); }) ==
        setting_spec("landmarks").choices.size());
  CHECK(distinct_policies("marginalize", [](const EngineSettings& s) {
          return make_marginalization_policy(s.marginalize);
        }) == setting_spec("marginalize").choices.size());
}

TEST_CASE("a value that names no policy is refused with the setting's choices") {
  CHECK(refusal([] { make_landmark_policy(static_cast<Landmarks>(42)); }) ==
        "landmarks=42: no such policy; expected one of state, msckf, smart");
  CHECK(refusal([] { make_marginalization_policy(static_cast<Marginalize>(42)); }) ==
        "marginalize=42: no such policy; expected one of oldest, msckf_third, msckf_sliding, okvis, none");
}

TEST_CASE("each marginalization policy lets go the states it documents") {
  auto departures = [](const std::string& choice, int window, int keyframes) {
    EngineSettings s = sensors(with_choice("marginalize", choice));
    s.window = window;
    s.keyframes = keyframes;
    RunningCost cost(s);
    fill(cost, 13);
    return make_marginalization_policy(s.marginalize)->departures(cost);
  };
  using Frames = std::vector<std::int64_t>;
  // oldest: the states beyond the window, before the step.
  const Departures oldest = departures("oldest", 10, 0);
  CHECK(oldest.before_update == std::vector<Frames>{{0, 1, 2}});
  CHECK(oldest.after_update.empty());
  // msckf_third: every third clone from the second oldest, never the newest, after the step (P1 Alg. 2).
  const Departures third = departures("msckf_third", 5, 0);
  CHECK(third.after_update == Frames{1, 4, 7, 10});
  CHECK(third.before_update.empty());
  // msckf_sliding: the oldest once more than `window` clones are held.
  CHECK(departures("msckf_sliding", 11, 0).after_update == Frames{0});
  CHECK(departures("msckf_sliding", 13, 0).after_update.empty());
  // okvis: the non-keyframes outside the IMU window lose their views and leave; frame 0 (a keyframe) stays.
  const Departures okvis = departures("okvis", 3, 5);
  CHECK(okvis.drop_vision == Frames{1, 2, 3, 4, 5, 6, 7, 8, 9});
  CHECK(okvis.before_update == std::vector<Frames>{{1, 2, 3, 4, 5, 6, 7, 8, 9}, {}});
  // none: nothing.
  const Departures none = departures("none", 1, 0);
  CHECK(none.before_update.empty());
  CHECK(none.after_update.empty());
  CHECK(none.drop_vision.empty());
}
