#pragma once
// The one declaration of the engine's user settings: for each EngineSettings field that a user may set, its
// name (the field's, the CLI's, run.json's), type, valid range or choices, where it applies and a one-line doc.
// Python's settings type, `--set` parsing, `slamlens presets --json`, run.json and docs/settings.md are read
// from this table (bindings/bind_estimators.cpp); nothing else parses or range-checks a setting.
#include <functional>
#include <string>
#include <variant>
#include <vector>

#include "slamlens/estimators/engine_settings.hpp"

namespace slamlens::estimators {

using SettingValue = std::variant<bool, long long, double, std::string>;

enum class SettingType { Boolean, Integer, Number, Choice };
const char* to_string(SettingType type);  // "bool", "int", "float", "choice"

// [lo, hi] with either end open; the bounds of an Integer setting are whole numbers.
struct SettingRange {
  double lo = 0.0, hi = 0.0;
  bool lo_open = false, hi_open = false;
  bool contains(double x) const;
  std::string text() const;  // "[0, 10000]", "(0, 1e+06]"
};

// Where a setting has an effect: `text` in the settings' own words ("landmarks=state or msckf"), `holds` on
// the settings. Elsewhere the engine ignores it: setting it is refused and run.json records null.
struct SettingCondition {
  std::string text;  // empty: everywhere
  std::function<bool(const EngineSettings&)> holds;
};

struct SettingSpec {
  std::string name;
  SettingType type = SettingType::Boolean;
  std::vector<std::string> choices;  // Choice, in the order of the enum's values
  SettingRange range;                // Integer, Number
  SettingCondition applies;
  std::string doc;
  std::function<SettingValue(const EngineSettings&)> get;
  std::function<void(EngineSettings&, const SettingValue&)> put;  // stores a value already checked

  bool applies_to(const EngineSettings& s) const { return !applies.holds || applies.holds(s); }
  // What a value may be, in words: "an integer in [0, 10000]", "one of gn, lm", "true or false".
  std::string expected() const;
};

const std::vector<SettingSpec>& settings_schema();
// Throws std::invalid_argument listing the known settings.
const SettingSpec& setting_spec(const std::string& name);

// Text as a value of the setting's type (bool: true/false/yes/no/on/off/1/0; numbers finite), checked against
// its range or choices. Throws std::invalid_argument "NAME=TEXT: expected ...".
SettingValue parse_setting(const SettingSpec& spec, const std::string& text);
// A typed value (from a preset table) checked like parse_setting; an int is accepted where a float is expected.
SettingValue check_setting(const SettingSpec& spec, const SettingValue& value);
std::string setting_text(const SettingValue& value);  // "true", "5", "0.02", "lm"

// `key=value` overrides applied in order (each parsed and range-checked), then every overridden setting must
// apply to the resulting policy, then the combinations are checked (validate_policy). Errors name the item.
EngineSettings apply_overrides(EngineSettings settings, const std::vector<std::string>& items);
// The combinations of settings the policies need (what validate() checks besides ranges and sensors).
void validate_policy(const EngineSettings& settings);
// Known-inconsistent combinations a run may still want (to compare them), as sentences to print.
std::vector<std::string> settings_notes(const EngineSettings& settings);

}  // namespace slamlens::estimators
