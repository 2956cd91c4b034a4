// Error paths of the settings schema and the engine: every refusal names the setting (or frame) and what is valid.
#include <doctest/doctest.h>

#include <string>

#include "slamlens/estimators/engine.hpp"
#include "slamlens/estimators/settings_schema.hpp"
#include "refusal.hpp"

using namespace slamlens;
using namespace slamlens::estimators;

namespace {

EngineSettings stereo_settings() {
  EngineSettings s;
  const models::Camera camera(450.0, 450.0, 376.0, 240.0, models::Distortion::None, Vec4::Zero(), 752, 480);
  s.cameras = {{camera, {Mat3::Identity(), Vec3::Zero()}}, {camera, {Mat3::Identity(), Vec3(0.11, 0.0, 0.0)}}};
  s.imu_noise = {1.7e-4, 2e-3, 1.9e-5, 3e-3};
  return s;
}

}  // namespace

TEST_CASE("the schema's defaults are the struct's and valid") {
  const EngineSettings defaults;
  validate_policy(defaults);
  for (const SettingSpec& spec : settings_schema()) {
    CAPTURE(spec.name);
    CHECK(!spec.doc.empty());
    CHECK(check_setting(spec, spec.get(defaults)) == spec.get(defaults));
  }
  CHECK(defaults.reintegrate_gyro == 0.02);
}

TEST_CASE("every choice of every setting is stored and read back under its own name") {
  for (const SettingSpec& spec : settings_schema()) {
    for (const std::string& choice : spec.choices) {
      EngineSettings s;
      spec.put(s, parse_setting(spec, choice));
      CHECK(std::get<std::string>(spec.get(s)) == choice);
    }
  }
}

TEST_CASE("text that is not a value of the setting is refused with what is valid") {
  const auto parse = [](const std::string& name, const std::string& text) {
    return refusal([&] { parse_setting(setting_spec(name), text); });
  };
  CHECK(parse("window", "1000000000000") == "window=1000000000000: expected an integer in [0, 10000]");
  CHECK(parse("window", "99999999999999999999999") == "window=99999999999999999999999: expected an integer in [0, 10000]");
  CHECK(parse("window", "5.0") == "window=5.0: expected an integer in [0, 10000]");
  CHECK(parse("window", "") == "window=: expected an integer in [0, 10000]");
  CHECK(parse("pixel_sigma", "inf") == "pixel_sigma=inf: expected a number in [0, 1000000]");
  CHECK(parse("pixel_sigma", "nan") == "pixel_sigma=nan: expected a number in [0, 1000000]");
  CHECK(parse("pixel_sigma", "1px") == "pixel_sigma=1px: expected a number in [0, 1000000]");
  CHECK(parse("min_parallax_deg", "-5") == "min_parallax_deg=-5: expected a number in [0, 180)");
  CHECK(parse("gating_chi2", "0") == "gating_chi2=0: expected a number in (0, 1e+12]");
  CHECK(parse("fej", "maybe") == "fej=maybe: expected true or false");
  CHECK(parse("solver", "newton") == "solver=newton: expected one of gn, lm");
  CHECK(contains(refusal([] { setting_spec("windw"); }), "unknown setting 'windw' (known: window, "));
  CHECK(std::get<bool>(parse_setting(setting_spec("fej"), "YES")));
  CHECK(std::get<long long>(parse_setting(setting_spec("window"), "+7")) == 7);
}

TEST_CASE("typed values are checked like text") {
  CHECK(contains(refusal([] { check_setting(setting_spec("fej"), 1LL); }), "fej=1: expected true or false"));
  CHECK(contains(refusal([] { check_setting(setting_spec("window"), 2.5); }), "expected an integer"));
  CHECK(std::get<double>(check_setting(setting_spec("horizon_s"), 2LL)) == 2.0);  // an int where a float goes
}

TEST_CASE("an override that does not apply to the resulting policy is refused with the reason") {
  EngineSettings fls;
  fls.landmark_model = LandmarkModel::InverseDepth;
  fls.reanchor = true;
  CHECK(refusal([&] { apply_overrides(fls, {"landmarks=smart", "reanchor=true"}) ; }) ==
        "--set reanchor=true: reanchor applies only with landmarks=state with landmark_model=inverse_depth, which "
        "these settings do not have; the engine would ignore it");
  // Inherited from the preset and made inapplicable by an override: kept, unused.
  const EngineSettings smart = apply_overrides(fls, {"landmarks=smart"});
  CHECK(!setting_spec("reanchor").applies_to(smart));
  CHECK(contains(refusal([] { apply_overrides({}, {"batch=true"}); }), "batch applies only with marginalize=none"));
  CHECK(refusal([] { apply_overrides({}, {"window"}); }) == "--set window: expected key=value");
}

TEST_CASE("combinations the policies cannot run are refused") {
  EngineSettings msckf;
  msckf.landmarks = Landmarks::Msckf;
  msckf.marginalize = Marginalize::MsckfThird;
  msckf.window = 5;
  validate_policy(msckf);
  CHECK(contains(refusal([&] { apply_overrides(msckf, {"window=0"}); }),
                 "window=0: marginalize=msckf_third needs window in [3, 10000]"));
  CHECK(contains(refusal([] { apply_overrides({}, {"landmarks=msckf"}); }),
                 "landmarks=msckf goes with marginalize=msckf_third"));
  CHECK(contains(refusal([] { apply_overrides({}, {"min_depth=200"}); }), "expected min_depth < max_depth"));
}

TEST_CASE("the engine refuses settings without sensors and bad frames, naming the frame") {
  CHECK(contains(refusal([] { Engine engine(EngineSettings{}); }), "cameras: expected 1 (mono) to 4 cameras, got 0"));
  EngineSettings mono_ekf = stereo_settings();
  mono_ekf.cameras.pop_back();
  CHECK(contains(refusal([&] { Engine engine(mono_ekf); }), "a window of one state (ekf, iekf) with a monocular"));
  EngineSettings bad = stereo_settings();
  bad.pixel_sigma = -1.0;  // a direct assignment bypasses the schema's setter; the engine still checks
  CHECK(refusal([&] { Engine engine(bad); }) == "pixel_sigma=-1: expected a number in [0, 1000000]");

  Engine engine(stereo_settings());
  CHECK(engine.settings().pixel_sigma == 1.0);  // pixel_sigma=0 and a noise-free stream: 1 px
  CHECK_THROWS_AS(engine.process_frame(0.1, {}, {}), std::logic_error);  // before initialize
  const manifold::NavState x0{Mat3::Identity(), Vec3::Zero(), Vec3::Zero()};
  const std::vector<TimedImuSample> imu{{0.0, Vec3::Zero(), Vec3(0.0, 0.0, 9.81)}};
  CHECK(contains(refusal([&] { engine.initialize(0.0, x0, Vec6::Zero(), -Mat15::Identity(), imu, {}); }),
                 "initial covariance is not positive definite"));
  Engine started(stereo_settings());
  started.initialize(0.0, x0, Vec6::Zero(), 1e-4 * Mat15::Identity(), imu, {});
  CHECK_THROWS_AS(started.initialize(0.0, x0, Vec6::Zero(), Mat15::Identity(), imu, {}), std::logic_error);
  try {
    started.process_frame(0.0, {}, {});
    FAIL("a frame at the same time was accepted");
  } catch (const EstimatorFailure& e) {
    CHECK(e.frame() == 1);
    CHECK(e.reason() == "frame time does not increase");
  }
}
