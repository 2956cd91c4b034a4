#include "slamlens/estimators/engine_settings.hpp"

#include <stdexcept>
#include <string>

namespace slamlens::estimators {

LandmarkPolicy parse_landmark_policy(const std::string& name) {
  if (name == "state") return LandmarkPolicy::State;
  if (name == "msckf") return LandmarkPolicy::Msckf;
  if (name == "smart") return LandmarkPolicy::Smart;
  throw std::invalid_argument("unknown landmark policy '" + name + "': expected state, msckf or smart");
}

CloneModel parse_clone_model(const std::string& name) {
  if (name == "full") return CloneModel::Full;
  if (name == "pose") return CloneModel::Pose;
  throw std::invalid_argument("unknown clone model '" + name + "': expected pose or full");
}

LandmarkParameterization parse_landmark_parameterization(const std::string& name) {
  if (name == "world_point") return LandmarkParameterization::WorldPoint;
  if (name == "inverse_depth") return LandmarkParameterization::InverseDepth;
  throw std::invalid_argument("unknown landmark model '" + name + "': expected world_point or inverse_depth");
}

MarginalizationPolicy parse_marginalization_policy(const std::string& name) {
  if (name == "oldest") return MarginalizationPolicy::Oldest;
  if (name == "msckf_third") return MarginalizationPolicy::MsckfThird;
  if (name == "msckf_sliding") return MarginalizationPolicy::MsckfSliding;
  if (name == "okvis") return MarginalizationPolicy::Okvis;
  if (name == "none") return MarginalizationPolicy::None;
  throw std::invalid_argument("unknown marginalization policy '" + name +
                              "': expected oldest, msckf_third, msckf_sliding, okvis or none");
}

void EngineSettings::validate() const {
  auto fail = [](const std::string& what) { throw std::invalid_argument("engine settings: " + what); };
  if (cameras.empty() || cameras.size() > static_cast<std::size_t>(models::kMaxCameras)) {
    fail("cameras: expected 1 (mono) to " + std::to_string(models::kMaxCameras) + " cameras, got " +
         std::to_string(cameras.size()));
  }
  if (marginalize == MarginalizationPolicy::Oldest && window < 1 && !(horizon_s > 0.0)) {
    fail("marginalize=oldest needs window >= 1 or horizon_s > 0");
  }
  if (marginalize == MarginalizationPolicy::MsckfThird && max_window < 3) fail("msckf_third needs max_window >= 3");
  if (marginalize == MarginalizationPolicy::MsckfSliding && max_window < 2) fail("msckf_sliding needs max_window >= 2");
  if (marginalize == MarginalizationPolicy::Okvis && (window < 1 || keyframes < 1)) {
    fail("okvis needs window >= 1 (IMU window) and keyframes >= 1");
  }
  const bool msckf_policy =
      marginalize == MarginalizationPolicy::MsckfThird || marginalize == MarginalizationPolicy::MsckfSliding;
  if ((landmarks == LandmarkPolicy::Msckf) != msckf_policy) {
    fail("landmarks=msckf goes with marginalize=msckf_third or msckf_sliding (and those only with landmarks=msckf)");
  }
  if (clones == CloneModel::Pose && landmarks != LandmarkPolicy::Msckf) {
    fail("clones=pose goes with landmarks=msckf (the other policies keep every state's velocity and bias)");
  }
  if (!(reintegrate_gyro >= 0.0) || !(reintegrate_accel >= 0.0)) {
    fail("reintegrate_gyro and reintegrate_accel must be >= 0 (0 = never re-preintegrate)");
  }
  const bool mono = cameras.size() == 1 || !stereo;
  const bool window_of_one = marginalize == MarginalizationPolicy::Oldest && window == 1 && !(horizon_s > 0.0);
  if (mono && window_of_one && landmarks == LandmarkPolicy::State) {
    // With one state a mono landmark rests on two consecutive views, and the older one is marginalized into the
    // prior before the update. When the update gates out the newer view (or it becomes unusable), the single
    // view left cannot fix the depth: the landmark's block is singular and cannot even be marginalized. Measured
    // on P2's mono torus: such failures after 3-7 s and 12-15 cm error after 4 s (msckf 2.7 cm).
    fail("a window of one state (ekf, iekf) with a monocular camera is not supported: a new landmark's depth "
         "rests on two consecutive views, the older of which is marginalized before the update, so rejecting the "
         "newer one leaves the landmark undetermined (singular). Mono needs a window of >= 2 states (e.g. swf "
         "with window=2) or landmarks=msckf; ekf/iekf need stereo");
  }
  if (landmarks == LandmarkPolicy::Smart && marginalize != MarginalizationPolicy::Oldest &&
      marginalize != MarginalizationPolicy::None) {
    fail("landmarks=smart goes with marginalize=oldest or none");
  }
  if (landmarks == LandmarkPolicy::Smart && first_estimate_jacobians) {
    // A smart residual's null-space basis N moves with the linearization point: r at x and J at the first
    // estimate would be projected on different bases.
    fail("landmarks=smart does not support first-estimate Jacobians (fej)");
  }
  if (drop_shared_observations && landmarks != LandmarkPolicy::State) {
    fail("drop_shared_observations goes with landmarks=state (msckf and smart keep no landmark variables)");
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
