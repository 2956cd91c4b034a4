// The policy each value of the settings `landmarks` and `marginalize` names. A new policy: its class in a file of
// its own with a factory, the factory's line here, and its name among the setting's choices (settings_schema.cpp,
// in the order of the enum's values in engine_settings.hpp).
#include <map>
#include <stdexcept>
#include <string>

#include "slamlens/estimators/policies.hpp"
#include "slamlens/estimators/settings_schema.hpp"

namespace slamlens::estimators {

std::unique_ptr<LandmarkPolicy> make_state_landmarks();  // landmarks_state.cpp
std::unique_ptr<LandmarkPolicy> make_msckf_tracks();     // landmarks_msckf.cpp
std::unique_ptr<LandmarkPolicy> make_smart_tracks();     // landmarks_smart.cpp

std::unique_ptr<MarginalizationPolicy> make_oldest_first();     // marginalize_oldest.cpp
std::unique_ptr<MarginalizationPolicy> make_msckf_third();      // marginalize_msckf_third.cpp
std::unique_ptr<MarginalizationPolicy> make_msckf_sliding();    // marginalize_msckf_sliding.cpp
std::unique_ptr<MarginalizationPolicy> make_okvis_windows();    // marginalize_okvis.cpp
std::unique_ptr<MarginalizationPolicy> make_keep_everything();  // marginalize_none.cpp

namespace {

template <class Policy, class Value>
std::unique_ptr<Policy> make(const std::map<Value, std::unique_ptr<Policy> (*)()>& registry, Value value,
                             const char* setting) {
  const auto it = registry.find(value);
  if (it == registry.end()) {
    std::string choices;
    for (const std::string& c : setting_spec(setting).choices) choices += (choices.empty() ? "" : ", ") + c;
    throw std::invalid_argument(std::string(setting) + "=" + std::to_string(static_cast<int>(value)) +
                                ": no such policy; expected one of " + choices);
  }
  return it->second();
}

}  // namespace

std::unique_ptr<LandmarkPolicy> make_landmark_policy(Landmarks landmarks) {
  static const std::map<Landmarks, std::unique_ptr<LandmarkPolicy> (*)()> registry = {
      {Landmarks::State, make_state_landmarks},
      {Landmarks::Msckf, make_msckf_tracks},
      {Landmarks::Smart, make_smart_tracks},
  };
  return make(registry, landmarks, "landmarks");
}

std::unique_ptr<MarginalizationPolicy> make_marginalization_policy(Marginalize marginalize) {
  static const std::map<Marginalize, std::unique_ptr<MarginalizationPolicy> (*)()> registry = {
      {Marginalize::Oldest, make_oldest_first},
      {Marginalize::MsckfThird, make_msckf_third},
      {Marginalize::MsckfSliding, make_msckf_sliding},
      {Marginalize::Okvis, make_okvis_windows},
      {Marginalize::None, make_keep_everything},
  };
  return make(registry, marginalize, "marginalize");
}

}  // namespace slamlens::estimators
