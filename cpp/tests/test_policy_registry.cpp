// The policy registry (policy_registry.cpp): every choice the schema offers for `landmarks` and `marginalize`
// names a policy of its own, a value without one cannot be constructed, and each marginalization policy lets
// go the states its documentation says.
#include <doctest/doctest.h>

#include <set>
#include <string>
#include <typeinfo>

#include "slamlens/estimators/policies.hpp"
#include "slamlens/estimators/settings_schema.hpp"

using namespace slamlens;
using namespace slamlens::estimators;

namespace {

EngineSettings with_choice(const std::string& setting, const std::string& choice) {
  EngineSettings s;
  const SettingSpec& spec = setting_spec(setting);
  spec.put(s, parse_setting(spec, choice));
  return s;
}

std::string refusal_of(Landmarks value) {
  try {
    make_landmark_policy(value);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

std::string refusal_of(Marginalize value) {
  try {
    make_marginalization_policy(value);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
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

TEST_CASE("every landmarks and marginalize choice of the schema names a policy of its own") {
  std::set<std::string> landmark_policies;
  for (const std::string& choice : setting_spec("landmarks").choices) {
    CAPTURE(choice);
    const auto policy = make_landmark_policy(with_choice("landmarks", choice).landmarks);
    REQUIRE(policy != nullptr);
    landmark_policies.insert(typeid(*policy).name());
  }
  CHECK(landmark_policies.size() == setting_spec("landmarks").choices.size());
  std::set<std::string> marginalization_policies;
  for (const std::string& choice : setting_spec("marginalize").choices) {
    CAPTURE(choice);
    const auto policy = make_marginalization_policy(with_choice("marginalize", choice).marginalize);
    REQUIRE(policy != nullptr);
    marginalization_policies.insert(typeid(*policy).name());
  }
  CHECK(marginalization_policies.size() == setting_spec("marginalize").choices.size());
}

TEST_CASE("a value that names no policy is refused with the setting's choices") {
  const std::string landmarks = refusal_of(static_cast<Landmarks>(42));
  CHECK(landmarks.find("landmarks=42: no such policy; expected one of state, msckf, smart") == 0);
  const std::string marginalize = refusal_of(static_cast<Marginalize>(42));
  CHECK(marginalize.find("marginalize=42: no such policy; expected one of oldest, msckf_third") == 0);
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
