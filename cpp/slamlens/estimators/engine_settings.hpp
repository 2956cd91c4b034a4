#pragma once
// The policy knobs of the one engine (DESIGN.md Sec. 1). Every named estimator (slamlens.estimators.presets) is a
// value of this struct; nothing else differs between them. Each field below the sensors is a user setting under
// the same name: settings_schema.cpp declares its type, valid range or choices, where it applies and its doc.
#include <string>
#include <vector>

#include "slamlens/manifold/pose.hpp"
#include "slamlens/models/camera.hpp"
#include "slamlens/models/imu_noise.hpp"
#include "slamlens/models/imu_preintegration.hpp"
#include "slamlens/models/imu_residual.hpp"
#include "slamlens/cost/loss_function.hpp"

namespace slamlens::estimators {

// How landmarks enter the running cost.
enum class Landmarks {
  State,  // variables from their first successful triangulation until marginalized (EKF, SWF, OKVIS, FLS, batch)
  Msckf,  // observations buffered; when the track ends or its clone is dropped: triangulate, add, GN, marginalize
  Smart,  // never variables: one smart residual per track (re-triangulated and eliminated at every linearization,
          // Forster et al. 2017; P2 "RI-FLS smart"), marginalized with the first of its states to leave
};

// How a landmark variable is parameterized.
enum class LandmarkModel {
  WorldPoint,    // Point3 p_W (additive chart)
  InverseDepth,  // (alpha, beta, rho) in the left camera of its anchor state (P2 eq. 42); marginalized with it
};

// Which navigation states leave the window, and when.
enum class Marginalize {
  Oldest,      // states beyond `window` (or older than `horizon_s`) are marginalized, oldest first
  MsckfThird,  // when the clones reach `window`, every third clone from the second oldest is marginalized
  MsckfSliding,  // OpenVINS's: once more than `window` clones are held, the oldest one leaves, one per frame
  Okvis,       // IMU window + keyframe window (Leutenegger et al. 2015)
  None,        // batch: nothing leaves
};

// What an MSCKF clone keeps (landmarks=msckf only).
enum class Clones {
  Full,  // NavState + Bias per clone, tied by the IMU residuals (a superset of P1's MSCKF)
  Pose,  // P1 Alg. 2 / 9: one IMU state; after its frame's update the previous one keeps its pose only (its
         // velocity and bias are marginalized: the EKF propagation of P1 Thm 5.1).
};

enum class GaussNewton { One, Converged };  // one step per update, or steps until converged
enum class Solver { Gn, Lm };               // Gauss-Newton or Levenberg-Marquardt steps
// The IMU residual's error (models/imu_residual.hpp): world = the world-frame error of the chart's family
// (traditional for the traditional charts, right-invariant for the RI chart; P2); body = Forster's body-frame
// error, invariant under the unobservable directions (what first-estimate Jacobians need).
enum class ImuError { World, Body };
// A prior r = R (x [-] x*) + r0: exact = Jacobian R D(x); fixed = R at any x (P2 eq. 18, cost/linear_prior.hpp),
// what keeps the right-invariant chart's constant nullspace unobservable.
enum class PriorJacobian { Exact, Fixed };

struct CameraSetup {
  models::Camera camera;
  manifold::Pose T_BC;  // camera to body
};

struct EngineSettings {
  // Policy (settings_schema.cpp documents each).
  int window = 1;
  double horizon_s = 0.0;
  bool horizon_after_update = false;
  int keyframes = 0;
  Landmarks landmarks = Landmarks::State;
  LandmarkModel landmark_model = LandmarkModel::WorldPoint;
  Marginalize marginalize = Marginalize::Oldest;
  Clones clones = Clones::Full;
  GaussNewton gauss_newton = GaussNewton::One;
  int max_iterations = 10;
  double cost_tolerance = 1e-12;
  double model_tolerance = 0.0;
  Solver solver = Solver::Gn;
  manifold::ChartKind chart = manifold::ChartKind::TraditionalGlobal;
  models::ImuJacobianMode imu_jacobians = models::ImuJacobianMode::Exact;
  ImuError imu_error = ImuError::World;
  models::ImuIntegration imu_integration = models::ImuIntegration::midpoint_attitude;
  bool fej = false;
  PriorJacobian prior_jacobian = PriorJacobian::Exact;
  bool reanchor = false;
  bool reanchor_in_prior = false;
  int max_reanchored = 0;
  bool delayed_marginalization = true;
  double kept_poses_s = 0.0;
  bool drop_shared_observations = false;
  bool stereo = true;
  // Huber at 3 sigma bounds the pull of an outlier on the step before the chi-square gate removes it, and
  // leaves inliers (99 % of them below 3 sigma) their least-squares weight (tests/test_outliers_routine.py).
  // P1's equivalence theorems are about plain least squares: their tests build problems without a loss.
  cost::LossFunction::Kind robust_loss = cost::LossFunction::Kind::Huber;
  double robust_scale = 3.0;
  double gating_chi2 = 5.991;
  double reintegrate_gyro = 0.02;
  double reintegrate_accel = 0.1;
  bool batch = false;
  // batch: iSAM2's relinearization threshold for the incremental per-frame step (solve/incremental_solver.hpp);
  // 0 = every residual linearized anew and the whole system refactorized at every frame.
  double relinearize_threshold = 0.0;
  // batch, incremental: the step before the chi-square gate writes only the estimates the gate and the re-solve
  // read (IncrementalOptions::defer_estimates); false: every step writes every estimate (the same values to
  // round-off).
  bool defer_estimates = true;
  double pixel_sigma = 0.0;
  int min_landmark_frames = 2;
  double min_parallax_deg = 1.0;
  double max_triangulation_px = 3.0;
  double min_depth = 0.1;
  double max_depth = 100.0;
  int max_frames_without_landmarks = 50;
  double divergence_speed = 100.0;

  // Sensors (from the stream's calibration; not settings).
  std::vector<CameraSetup> cameras;  // 1 (mono) to models::kMaxCameras (stereo: left, right, ...)
  models::ImuNoise imu_noise;
  Vec3 gravity = Vec3(0.0, 0.0, -9.81);
  double stream_pixel_sigma = 0.0;  // the stream's measurement sigma, used when pixel_sigma = 0

  // Throws std::invalid_argument naming the offending setting and what is valid: every setting's range and
  // choices (settings_schema.cpp), the combinations the policies need, and the sensors.
  void validate() const;
  // The settings as an engine runs them: stereo only with two or more cameras, pixel_sigma = 0 replaced by the
  // stream's (1 px for a noise-free stream).
  EngineSettings as_used() const;

  bool until_converged() const { return gauss_newton == GaussNewton::Converged; }
  bool levenberg_marquardt() const { return solver == Solver::Lm; }
  // The batch's per-frame Gauss-Newton step through the incremental solver (relinearize_threshold > 0).
  bool incremental_batch() const {
    return batch && marginalize == Marginalize::None && relinearize_threshold > 0.0 && !until_converged() &&
           !levenberg_marquardt();
  }
  // State landmarks anchored by inverse depth and re-anchored when the anchor leaves: where reanchor_in_prior,
  // max_reanchored, delayed_marginalization and kept_poses_s apply.
  bool reanchors_landmarks() const {
    return landmarks == Landmarks::State && landmark_model == LandmarkModel::InverseDepth && reanchor;
  }
  cost::LossFunction loss() const { return {robust_loss, robust_scale}; }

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
