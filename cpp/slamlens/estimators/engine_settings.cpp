#include "slamlens/estimators/engine_settings.hpp"

#include <stdexcept>

namespace slamlens::estimators {

LandmarkPolicy parse_landmark_policy(const std::string& name) {
  if (name == "state") return LandmarkPolicy::State;
  if (name == "msckf") return LandmarkPolicy::Msckf;
  if (name == "smart") {
    throw std::invalid_argument("landmarks=smart (landmarks re-eliminated in every update) is not implemented yet");
  }
  throw std::invalid_argument("unknown landmark policy '" + name + "': expected state or msckf");
}

LandmarkParameterization parse_landmark_parameterization(const std::string& name) {
  if (name == "world_point") return LandmarkParameterization::WorldPoint;
  if (name == "inverse_depth") return LandmarkParameterization::InverseDepth;
  throw std::invalid_argument("unknown landmark model '" + name + "': expected world_point or inverse_depth");
}

MarginalizationPolicy parse_marginalization_policy(const std::string& name) {
  if (name == "oldest") return MarginalizationPolicy::Oldest;
  if (name == "msckf_third") return MarginalizationPolicy::MsckfThird;
  if (name == "okvis") return MarginalizationPolicy::Okvis;
  if (name == "none") return MarginalizationPolicy::None;
  throw std::invalid_argument("unknown marginalization policy '" + name +
                              "': expected oldest, msckf_third, okvis or none");
}

void EngineSettings::validate() const {
  auto fail = [](const std::string& what) { throw std::invalid_argument("engine settings: " + what); };
  if (cameras.empty() || cameras.size() > 2) fail("cameras: expected 1 (mono) or 2 (stereo) cameras");
  if (marginalize == MarginalizationPolicy::Oldest && window < 1 && !(horizon_s > 0.0)) {
    fail("marginalize=oldest needs window >= 1 or horizon_s > 0");
  }
  if (marginalize == MarginalizationPolicy::MsckfThird && max_window < 3) fail("msckf_third needs max_window >= 3");
  if (marginalize == MarginalizationPolicy::Okvis && (window < 1 || keyframes < 1)) {
    fail("okvis needs window >= 1 (IMU window) and keyframes >= 1");
  }
  if (landmarks == LandmarkPolicy::Msckf && marginalize != MarginalizationPolicy::MsckfThird) {
    fail("landmarks=msckf goes with marginalize=msckf_third");
  }
  if (max_iterations < 1) fail("max_iterations must be >= 1");
  if (!(relative_cost_tolerance >= 0.0 && relative_cost_tolerance < 1.0)) {
    fail("relative_cost_tolerance must be in [0, 1)");
  }
  if (!(model_tolerance >= 0.0 && model_tolerance < 1.0)) fail("model_tolerance must be in [0, 1)");
  if (!(pixel_sigma > 0.0)) fail("pixel_sigma must be > 0");
  if (!(gating_chi2 > 0.0)) fail("gating_chi2 must be > 0");
  imu_noise.validate();
}

}  // namespace slamlens::estimators
