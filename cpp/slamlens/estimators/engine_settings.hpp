#pragma once
// The policy knobs of the one engine (DESIGN.md Sec. 1). Every named estimator (slamlens.estimators.presets) is a
// value of this struct; nothing else differs between them.
#include <string>
#include <vector>

#include "slamlens/models/imu_residual.hpp"
#include "slamlens/cost/loss_function.hpp"
#include "slamlens/manifold/pose.hpp"
#include "slamlens/models/camera.hpp"
#include "slamlens/models/imu_noise.hpp"
#include "slamlens/models/triangulation.hpp"

namespace slamlens::estimators {

// How landmarks enter the running cost.
enum class LandmarkPolicy {
  State,  // variables from their first successful triangulation until marginalized (EKF, SWF, OKVIS, FLS, batch)
  Msckf,  // observations buffered; when the track ends or its clone is dropped: triangulate, add, GN, marginalize
  Smart,  // never variables: one smart residual per track (re-triangulated and eliminated at every linearization,
          // Forster et al. 2017; P2 "RI-FLS smart"), marginalized with the first of its states to leave
};

// How a landmark variable is parameterized.
enum class LandmarkParameterization {
  WorldPoint,    // Point3 p_W (additive chart)
  InverseDepth,  // (alpha, beta, rho) in the left camera of its anchor state (P2 eq. 42); marginalized with it
};

// Which navigation states leave the window, and when.
enum class MarginalizationPolicy {
  Oldest,      // states beyond `window` (or older than `horizon_s`) are marginalized, oldest first
  MsckfThird,  // when the clones reach max_window, every third clone from the second oldest is marginalized
  MsckfSliding,  // OpenVINS's: once more than max_window clones are held, the oldest one leaves, one per frame
  Okvis,       // IMU window + keyframe window (Leutenegger et al. 2015)
  None,        // batch: nothing leaves
};

// What an MSCKF clone keeps (landmarks=msckf only).
enum class CloneModel {
  Full,  // NavState + Bias per clone, tied by the IMU residuals (a superset of P1's MSCKF)
  Pose,  // P1 Alg. 2 / 9: one IMU state; after its frame's update the previous one keeps its pose only (its
         // velocity and bias are marginalized: the EKF propagation of P1 Thm 5.1). Traditional charts only.
};

LandmarkPolicy parse_landmark_policy(const std::string& name);
CloneModel parse_clone_model(const std::string& name);
LandmarkParameterization parse_landmark_parameterization(const std::string& name);
MarginalizationPolicy parse_marginalization_policy(const std::string& name);

struct CameraSetup {
  models::Camera camera;
  manifold::Pose T_BC;  // camera to body
};

struct EngineSettings {
  // Policy.
  int window = 1;
  int max_window = 0;
  double horizon_s = 0.0;
  // Fixed-lag horizon as GTSAM's smoothers apply it (update, then marginalize what is older than the lag): a state
  // takes part in the update of the first frame more than horizon_s after it and leaves before the next one, so
  // each update holds the states of the previous frame's horizon (at 10 Hz and 1 s: 12, not 11).
  bool horizon_after_update = false;
  int keyframes = 0;
  LandmarkPolicy landmarks = LandmarkPolicy::State;
  LandmarkParameterization landmark_model = LandmarkParameterization::WorldPoint;
  MarginalizationPolicy marginalize = MarginalizationPolicy::Oldest;
  CloneModel clones = CloneModel::Full;
  bool until_converged = false;
  int max_iterations = 10;
  // "Until converged" stops when an accepted step lowers the cost by at most this fraction of it (or the step is
  // below 1e-10). The default iterates to round-off (what the equivalence tests need); a smoother needs no more
  // than the decrease that is small beside the cost's own spread (chi-square: sqrt(2 m) for m rows).
  double relative_cost_tolerance = 1e-12;
  // And (when > 0) after a step whose decrease the linearized model predicted to within this fraction of the
  // cost (solve::ConvergenceCriteria::model_tolerance): saves the last, confirming linearization. 0: off.
  double model_tolerance = 0.0;
  bool levenberg_marquardt = false;
  manifold::ChartKind chart = manifold::ChartKind::TraditionalGlobal;
  models::ImuJacobianMode imu_jacobians = models::ImuJacobianMode::Exact;
  // The IMU residual's error (models/imu_residual.hpp): false = the world-frame error of the chart's family
  // (traditional for the traditional charts, right-invariant for the RI chart; P2), true = Forster's body-frame
  // error, invariant under the unobservable directions (what first-estimate Jacobians need).
  bool imu_error_in_body = false;
  // Where each IMU step applies the specific force (models/imu_preintegration.hpp): mid-step attitude by default.
  models::ImuIntegration imu_integration = models::ImuIntegration::midpoint_attitude;
  bool first_estimate_jacobians = false;
  // Priors (the initial one and every marginalization's) keep the Jacobian R at any value instead of R D(x [-] x*)
  // (cost/linear_prior.hpp): P2 eq. 18, and what keeps the right-invariant chart's constant nullspace unobservable.
  bool fixed_prior_jacobian = false;
  // Inverse-depth landmarks: before their anchor state is marginalized, move those still observed by a window
  // state to the oldest such state (Engine::reanchor_landmarks) instead of marginalizing them with the anchor.
  bool reanchor = false;
  // With reanchor: also move landmarks already in a marginalization prior, transforming the prior's columns by
  // the change of variables (landmark_reanchoring.hpp); otherwise those are marginalized with their anchor.
  bool reanchor_in_prior = false;
  // Opt-in approximation (landmarks=state; changes the estimator): when states are marginalized, their
  // reprojection residuals to landmarks that a staying state still observes are dropped instead of marginalized
  // (the sparsification of VINS-Mono-style windows). The prior then stays over states, so the landmarks' 3x3
  // Schur complement stays block-diagonal; off (the default), the prior is dense over every landmark a
  // marginalized state saw, and with long tracks the reduced system holds 3 per such landmark (P1's exact
  // SWF: ~450 of ~600 unknowns on a 150-landmark EuRoC replay). The dropped views' information is lost.
  bool drop_shared_observations = false;
  bool stereo = true;
  cost::LossFunction loss;
  double gating_chi2 = 5.991;  // per 2-dof observation; a 2n-row one (n cameras) uses the 2n-dof quantile
  // An IMU interval is re-preintegrated from its raw samples when the bias estimate of its first state has moved
  // more than this from the preintegration's linearization point (|db_g| rad/s, |db_a| m/s^2); 0 = never.
  // The presets' values and their justification: presets.py.
  double reintegrate_gyro = 0.0;
  double reintegrate_accel = 0.0;

  // Sensors.
  std::vector<CameraSetup> cameras;  // 1 (mono) to models::kMaxCameras (stereo: left, right, ...)
  models::ImuNoise imu_noise;
  Vec3 gravity = Vec3(0.0, 0.0, -9.81);
  double pixel_sigma = 1.0;

  // Landmark initialization and failure detection.
  models::TriangulationGate triangulation;
  int max_frames_without_landmarks = 50;  // then the run is reported as failed
  double divergence_speed = 100.0;       // m/s; a faster estimate is reported as divergence

  void validate() const;  // throws std::invalid_argument naming the offending setting

  // Chi-square gate of one observation with `rows` whitened rows: gating_chi2 is given for a 2-dof (mono)
  // observation; one seen by n cameras (2n rows) is scaled by the ratio of the 95 % quantiles (stereo:
  // 9.488 / 5.991).
  double observation_gate(int rows) const {
    static constexpr double kChi2_95[] = {5.991, 9.488, 12.592, 15.507};  // 2, 4, 6, 8 dof
    static_assert(sizeof(kChi2_95) / sizeof(double) >= models::kMaxCameras);
    const int n = rows / 2;
    return n <= 1 ? gating_chi2 : gating_chi2 * (kChi2_95[n - 1] / kChi2_95[0]);
  }
};

}  // namespace slamlens::estimators
