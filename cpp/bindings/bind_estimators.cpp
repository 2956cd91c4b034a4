#include <nanobind/eigen/dense.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "bindings.hpp"
#include "slamlens/estimators/engine.hpp"
#include "slamlens/estimators/landmark_reanchoring.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace slamlens::bindings {

using estimators::Engine;
using estimators::EngineSettings;
using RowMatrixX7 = Eigen::Matrix<double, Eigen::Dynamic, 7, Eigen::RowMajor>;
using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using IdVector = Eigen::Matrix<std::int64_t, Eigen::Dynamic, 1>;

namespace {

// One frame's arrays -> engine inputs. imu: N x 7 (t, wx, wy, wz, ax, ay, az); uv: N x 2C, landmark i's pixel
// in camera c at columns (2c, 2c + 1), NaN where camera c does not see it (a Frame's (N, C, 2) uv, reshaped).
std::vector<estimators::TimedImuSample> imu_samples(const RowMatrixX7& imu) {
  std::vector<estimators::TimedImuSample> out(imu.rows());
  for (Eigen::Index i = 0; i < imu.rows(); ++i) {
    out[i] = {imu(i, 0), imu.row(i).segment<3>(1).transpose(), imu.row(i).segment<3>(4).transpose()};
  }
  return out;
}

std::vector<estimators::FrameObservation> observations(const IdVector& ids, const RowMatrixXd& uv) {
  if (uv.rows() != ids.rows()) {
    throw std::invalid_argument("observations: " + std::to_string(ids.rows()) + " landmark ids but " +
                                std::to_string(uv.rows()) + " pixel rows");
  }
  if (uv.cols() % 2 != 0 || uv.cols() / 2 > models::kMaxCameras) {
    throw std::invalid_argument("observations: pixel rows have " + std::to_string(uv.cols()) +
                                " columns, expected (u, v) of 1 to " + std::to_string(models::kMaxCameras) +
                                " cameras");
  }
  std::vector<estimators::FrameObservation> out(ids.rows());
  for (Eigen::Index i = 0; i < ids.rows(); ++i) {
    out[i].landmark = ids(i);
    for (Eigen::Index c = 0; c < uv.cols() / 2; ++c) {
      const Vec2 z = uv.row(i).segment<2>(2 * c).transpose();
      out[i].uv[c] = z;
      out[i].seen[c] = z.allFinite();
    }
  }
  return out;
}

// A setting with two values: false for `off`, true for `on`; anything else is an error naming the setting.
bool two_way(const char* setting, const std::string& value, const char* off, const char* on) {
  if (value != off && value != on) {
    throw std::invalid_argument(std::string("unknown ") + setting + " '" + value + "': expected '" + off + "' or '" +
                                on + "'");
  }
  return value == on;
}

}  // namespace

void bind_estimators(nb::module_& m) {
  nb::exception<estimators::EstimatorFailure>(m, "EstimatorFailure", PyExc_RuntimeError);

  nb::class_<estimators::CameraSetup>(m, "CameraSetup")
      .def(
          "__init__",
          [](estimators::CameraSetup* self, const models::Camera& camera, const Mat4& T_BC) {
            new (self) estimators::CameraSetup{camera, {T_BC.topLeftCorner<3, 3>(), T_BC.topRightCorner<3, 1>()}};
          },
          "camera"_a, "T_BC"_a);

  nb::class_<EngineSettings>(m, "EngineSettings")
      .def(nb::init<>())
      .def_rw("window", &EngineSettings::window)
      .def_rw("max_window", &EngineSettings::max_window)
      .def_rw("horizon_s", &EngineSettings::horizon_s)
      .def_rw("horizon_after_update", &EngineSettings::horizon_after_update)
      .def_rw("keyframes", &EngineSettings::keyframes)
      .def_rw("until_converged", &EngineSettings::until_converged)
      .def_rw("max_iterations", &EngineSettings::max_iterations)
      .def_rw("relative_cost_tolerance", &EngineSettings::relative_cost_tolerance)
      .def_rw("model_tolerance", &EngineSettings::model_tolerance)
      .def_rw("levenberg_marquardt", &EngineSettings::levenberg_marquardt)
      .def_rw("first_estimate_jacobians", &EngineSettings::first_estimate_jacobians)
      .def_rw("reanchor", &EngineSettings::reanchor)
      .def_rw("reanchor_in_prior", &EngineSettings::reanchor_in_prior)
      .def_rw("drop_shared_observations", &EngineSettings::drop_shared_observations)
      .def_rw("stereo", &EngineSettings::stereo)
      .def_rw("gating_chi2", &EngineSettings::gating_chi2)
      .def_rw("reintegrate_gyro", &EngineSettings::reintegrate_gyro)
      .def_rw("reintegrate_accel", &EngineSettings::reintegrate_accel)
      .def("set_clones", [](EngineSettings& s, const std::string& v) { s.clones = estimators::parse_clone_model(v); })
      .def_rw("cameras", &EngineSettings::cameras)
      .def_rw("gravity", &EngineSettings::gravity)
      .def_rw("pixel_sigma", &EngineSettings::pixel_sigma)
      .def_rw("max_frames_without_landmarks", &EngineSettings::max_frames_without_landmarks)
      .def_rw("divergence_speed", &EngineSettings::divergence_speed)
      .def("set_landmarks", [](EngineSettings& s, const std::string& v) { s.landmarks = estimators::parse_landmark_policy(v); })
      .def("set_landmark_model",
           [](EngineSettings& s, const std::string& v) {
             s.landmark_model = estimators::parse_landmark_parameterization(v);
           })
      .def("set_marginalize",
           [](EngineSettings& s, const std::string& v) { s.marginalize = estimators::parse_marginalization_policy(v); })
      .def("set_chart", [](EngineSettings& s, const std::string& v) { s.chart = manifold::parse_chart_kind(v); })
      .def("set_imu_jacobians",
           [](EngineSettings& s, const std::string& v) { s.imu_jacobians = models::parse_imu_jacobian_mode(v); })
      .def("set_imu_error",
           [](EngineSettings& s, const std::string& v) { s.imu_error_in_body = two_way("imu_error", v, "world", "body"); })
      .def("set_prior_jacobian",
           [](EngineSettings& s, const std::string& v) {
             s.fixed_prior_jacobian = two_way("prior_jacobian", v, "exact", "fixed");
           })
      .def("set_imu_integration",
           [](EngineSettings& s, const std::string& v) { s.imu_integration = models::parse_imu_integration(v); })
      .def("set_robust_loss",
           [](EngineSettings& s, const std::string& name, double scale) { s.loss = cost::make_loss(name, scale); })
      .def("set_imu_noise",
           [](EngineSettings& s, double gyro, double accel, double gyro_walk, double accel_walk) {
             s.imu_noise = {gyro, accel, gyro_walk, accel_walk};
           },
           "gyro_noise_density"_a, "accel_noise_density"_a, "gyro_random_walk"_a, "accel_random_walk"_a)
      .def("set_triangulation",
           [](EngineSettings& s, double min_parallax_deg, double min_depth, double max_depth, double max_px) {
             s.triangulation.min_parallax_deg = min_parallax_deg;
             s.triangulation.min_depth = min_depth;
             s.triangulation.max_depth = max_depth;
             s.triangulation.max_reprojection_px = max_px;
           },
           "min_parallax_deg"_a, "min_depth"_a, "max_depth"_a, "max_reprojection_px"_a)
      .def("validate", &EngineSettings::validate);

  nb::class_<estimators::FrameResult>(m, "FrameResult")
      .def_prop_ro("frame", [](const estimators::FrameResult& r) { return r.state.frame; })
      .def_prop_ro("t", [](const estimators::FrameResult& r) { return r.state.t; })
      .def_prop_ro("R", [](const estimators::FrameResult& r) { return r.state.x.R; })
      .def_prop_ro("v", [](const estimators::FrameResult& r) { return r.state.x.v; })
      .def_prop_ro("p", [](const estimators::FrameResult& r) { return r.state.x.p; })
      .def_prop_ro("bias", [](const estimators::FrameResult& r) { return r.state.bias; })
      .def_ro("covariance", &estimators::FrameResult::covariance)
      .def_ro("landmarks_used", &estimators::FrameResult::landmarks_used)
      .def_ro("landmarks_rejected", &estimators::FrameResult::landmarks_rejected)
      .def_ro("landmarks_in_window", &estimators::FrameResult::landmarks_in_window)
      .def_ro("landmarks_in_priors", &estimators::FrameResult::landmarks_in_priors)
      .def_ro("states_in_window", &estimators::FrameResult::states_in_window)
      .def_ro("iterations", &estimators::FrameResult::iterations)
      .def_ro("reintegrations", &estimators::FrameResult::reintegrations)
      .def_ro("landmarks_undetermined", &estimators::FrameResult::landmarks_undetermined)
      .def_ro("visual_chi2", &estimators::FrameResult::visual_chi2)
      .def_ro("visual_dof", &estimators::FrameResult::visual_dof)
      .def_ro("imu_gap_s", &estimators::FrameResult::imu_gap_s)
      .def_ro("seconds", &estimators::FrameResult::seconds);

  m.def(
      "integrate_interval",
      [](models::ImuPreintegration& pim, const Eigen::Matrix<double, 7, 1>& previous, const RowMatrixX7& imu,
         double t0, double t1) {
        const estimators::TimedImuSample before{previous(0), previous.segment<3>(1), previous.segment<3>(4)};
        return estimators::integrate_interval(pim, before, imu_samples(imu), t0, t1);
      },
      "pim"_a, "previous"_a, "samples"_a, "t0"_a, "t1"_a,
      "Integrate one frame interval as the engine does (previous: t, gyro, accel of the last sample before t0); "
      "returns the longest stretch without a sample.");
  m.def(
      "reanchor_inverse_depth",
      [](cost::Problem& problem, const std::vector<std::tuple<cost::VariableId, cost::VariableId, cost::VariableId>>& items,
         const Mat4& T_BC, bool first_estimate_jacobians) {
        std::vector<estimators::Reanchoring> list;
        for (const auto& [landmark, old_anchor, new_anchor] : items) list.push_back({landmark, old_anchor, new_anchor});
        return estimators::reanchor_inverse_depth(problem, list, {T_BC.topLeftCorner<3, 3>(), T_BC.topRightCorner<3, 1>()},
                                                  first_estimate_jacobians);
      },
      "problem"_a, "items"_a, "T_BC"_a, "first_estimate_jacobians"_a = false,
      "Re-anchor inverse-depth landmarks, items (landmark, old_anchor, new_anchor), in the camera T_BC of their new "
      "anchor body variable: values and columns in every linear prior (landmark_reanchoring.hpp); their reprojection "
      "residuals are the caller's to re-add. Returns per item whether it was done (not: the point is behind the new "
      "camera; nothing changed).");

  nb::class_<Engine>(m, "Engine", "The one engine; a preset is an EngineSettings value.")
      .def(nb::init<EngineSettings>(), "settings"_a)
      .def(
          "initialize",
          [](Engine& e, double t, const Mat3& R, const Vec3& v, const Vec3& p, const Vec6& bias, const Mat15& P0,
             const RowMatrixX7& imu, const IdVector& ids, const RowMatrixXd& uv) {
            return e.initialize(t, {R, v, p}, bias, P0, imu_samples(imu), observations(ids, uv));
          },
          "t"_a, "R"_a, "v"_a, "p"_a, "bias"_a, "P0"_a, "imu"_a, "ids"_a, "uv"_a)
      .def(
          "process_frame",
          [](Engine& e, double t, const RowMatrixX7& imu, const IdVector& ids, const RowMatrixXd& uv) {
            return e.process_frame(t, imu_samples(imu), observations(ids, uv));
          },
          "t"_a, "imu"_a, "ids"_a, "uv"_a,
          "One frame: IMU rows (t, w, a) since the previous frame; landmark ids with their pixels, N x 2C (u, v per "
          "camera, NaN = not seen). Raises EstimatorFailure with the frame and reason.")
      .def_prop_ro("reintegrations", &Engine::reintegrations, "IMU intervals re-preintegrated so far")
      .def("finalize", &Engine::finalize, "Gauss-Newton until converged on the window (batch: the whole run).")
      .def("window_states", [](const Engine& e) {
        std::vector<std::tuple<std::int64_t, double, Mat3, Vec3, Vec3, Vec6>> out;
        for (const auto& s : e.window_states()) out.emplace_back(s.frame, s.t, s.x.R, s.x.v, s.x.p, s.bias);
        return out;
      });
}

}  // namespace slamlens::bindings
