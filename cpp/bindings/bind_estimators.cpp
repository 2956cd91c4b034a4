#include <nanobind/eigen/dense.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>

#include "bindings.hpp"
#include "slamlens/estimators/engine.hpp"
#include "slamlens/estimators/landmark_reanchoring.hpp"
#include "slamlens/estimators/settings_schema.hpp"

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

// A Python value as a setting's value: bool, int, float or str (the schema checks it against the setting).
estimators::SettingValue to_setting_value(const estimators::SettingSpec& spec, nb::handle value) {
  if (PyBool_Check(value.ptr())) return nb::cast<bool>(value);
  if (PyLong_Check(value.ptr())) {
    int overflow = 0;
    const long long i = PyLong_AsLongLongAndOverflow(value.ptr(), &overflow);
    if (overflow != 0) throw std::invalid_argument(spec.name + "=" + nb::cast<std::string>(nb::str(value)) +
                                                   ": expected " + spec.expected());
    return i;
  }
  if (PyFloat_Check(value.ptr())) return nb::cast<double>(value);
  if (PyUnicode_Check(value.ptr())) return nb::cast<std::string>(value);
  throw std::invalid_argument(spec.name + "=" + nb::cast<std::string>(nb::repr(value)) + ": expected " +
                              spec.expected());
}

nb::object to_python(const estimators::SettingValue& value) {
  return std::visit([](const auto& v) -> nb::object { return nb::cast(v); }, value);
}

void set_value(EngineSettings& s, const std::string& name, nb::handle value) {
  const estimators::SettingSpec& spec = estimators::setting_spec(name);
  spec.put(s, estimators::check_setting(spec, to_setting_value(spec, value)));
}

// name -> value as the engine uses it; None where the setting does not apply to these settings' policy.
nb::dict to_dict(const EngineSettings& s) {
  nb::dict out;
  for (const estimators::SettingSpec& spec : estimators::settings_schema()) {
    out[spec.name.c_str()] = spec.applies_to(s) ? to_python(spec.get(s)) : nb::none();
  }
  return out;
}

nb::list schema_rows() {
  const EngineSettings defaults;
  nb::list rows;
  for (const estimators::SettingSpec& spec : estimators::settings_schema()) {
    nb::dict row;
    row["name"] = spec.name;
    row["type"] = estimators::to_string(spec.type);
    row["default"] = to_python(spec.get(defaults));
    if (spec.type == estimators::SettingType::Choice) {
      row["choices"] = spec.choices;
    } else if (spec.type != estimators::SettingType::Boolean) {
      row["range"] = spec.range.text();
    }
    row["expected"] = spec.expected();
    row["applies_to"] = spec.applies.text.empty() ? std::string("every policy") : spec.applies.text;
    row["doc"] = spec.doc;
    rows.append(row);
  }
  return rows;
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

  auto settings = nb::class_<EngineSettings>(
      m, "EngineSettings",
      "The engine's settings: one attribute per setting of settings_schema() (checked on assignment), and the "
      "sensors (cameras, IMU noise, gravity, the stream's pixel sigma).");
  settings.def(nb::init<>())
      .def("__copy__", [](const EngineSettings& s) { return EngineSettings(s); })
      // Two settings are equal when every setting of the schema has the same value (the sensors aside): the same
      // estimator. Hashable, so that identical settings can be found (slamlens compare runs them once).
      .def("__eq__", [](const EngineSettings& a, const EngineSettings& b) {
        for (const estimators::SettingSpec& spec : estimators::settings_schema()) {
          if (spec.get(a) != spec.get(b)) return false;
        }
        return true;
      })
      .def("__hash__", [](const EngineSettings& s) {
        std::size_t h = 0;
        for (const estimators::SettingSpec& spec : estimators::settings_schema()) {
          h = h * 1000003u ^ std::hash<estimators::SettingValue>{}(spec.get(s));
        }
        return h;
      })
      .def("set", &set_value, "name"_a, "value"_a, "Set one setting by name (checked against the schema).")
      .def("to_dict", &to_dict,
           "Every setting by name as the engine uses it; None where it does not apply to this policy.")
      .def("applies", [](const EngineSettings& s, const std::string& name) {
        return estimators::setting_spec(name).applies_to(s);
      }, "name"_a)
      .def("notes", &estimators::settings_notes,
           "Known-inconsistent combinations a run may still want (to compare them), as sentences.")
      .def_rw("cameras", &EngineSettings::cameras)
      .def_rw("gravity", &EngineSettings::gravity)
      .def_rw("stream_pixel_sigma", &EngineSettings::stream_pixel_sigma)
      .def("set_imu_noise",
           [](EngineSettings& s, double gyro, double accel, double gyro_walk, double accel_walk) {
             s.imu_noise = {gyro, accel, gyro_walk, accel_walk};
           },
           "gyro_noise_density"_a, "accel_noise_density"_a, "gyro_random_walk"_a, "accel_random_walk"_a)
      .def("as_used", &EngineSettings::as_used)
      .def("validate", &EngineSettings::validate);
  for (const estimators::SettingSpec& spec : estimators::settings_schema()) {
    settings.def_prop_rw(
        spec.name.c_str(), [&spec](const EngineSettings& s) { return to_python(spec.get(s)); },
        [&spec](EngineSettings& s, nb::handle value) {
          spec.put(s, estimators::check_setting(spec, to_setting_value(spec, value)));
        },
        spec.doc.c_str());
  }
  m.def("settings_schema", &schema_rows,
        "The engine settings: name, type, default, choices or range, expected, applies_to, doc (one row each).");
  m.def("apply_overrides", &estimators::apply_overrides, "settings"_a, "items"_a,
        "Settings with `key=value` items applied: each parsed and range-checked, each applying to the resulting "
        "policy, and the combinations valid. Raises ValueError naming the item and what is valid.");
  m.def(
      "parse_setting_text",
      [](const std::string& name, const std::string& type, const std::string& text) {
        // The same spelling rules for settings declared elsewhere (the GTSAM peers' dataclass).
        estimators::SettingSpec spec;
        spec.name = name;
        if (type == "bool") {
          spec.type = estimators::SettingType::Boolean;
        } else if (type == "int" || type == "float") {
          spec.type = type == "int" ? estimators::SettingType::Integer : estimators::SettingType::Number;
          spec.range = {-HUGE_VAL, HUGE_VAL, false, false};
        } else {
          return nb::cast(text);
        }
        return to_python(estimators::parse_setting(spec, text));
      },
      "name"_a, "type"_a, "text"_a,
      "TEXT parsed as TYPE (bool, int, float; anything else: the text) by the rules of --set; ValueError naming "
      "NAME otherwise.");

  nb::class_<solve::IncrementalStepStats>(m, "IncrementalStepStats")
      .def_ro("linearized", &solve::IncrementalStepStats::linearized)
      .def_ro("relinearized_states", &solve::IncrementalStepStats::relinearized_states)
      .def_ro("relinearized_landmarks", &solve::IncrementalStepStats::relinearized_landmarks)
      .def_ro("landmarks_updated", &solve::IncrementalStepStats::landmarks_updated)
      .def_ro("refactored_columns", &solve::IncrementalStepStats::refactored_columns)
      .def_ro("refactored_flops", &solve::IncrementalStepStats::refactored_flops)
      .def_ro("solved_rows", &solve::IncrementalStepStats::solved_rows)
      .def_ro("columns", &solve::IncrementalStepStats::columns);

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
      .def_ro("tracks_refused", &estimators::FrameResult::tracks_refused)
      .def_ro("tracks_low_parallax", &estimators::FrameResult::tracks_low_parallax)
      .def_ro("visual_chi2", &estimators::FrameResult::visual_chi2)
      .def_ro("visual_dof", &estimators::FrameResult::visual_dof)
      .def_ro("imu_gap_s", &estimators::FrameResult::imu_gap_s)
      .def_ro("seconds", &estimators::FrameResult::seconds)
      .def_ro("incremental", &estimators::FrameResult::incremental);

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
      .def(nb::init<const EngineSettings&>(), "settings"_a)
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
      .def_prop_ro("settings", [](const Engine& e) { return e.settings(); },
                   "The settings the engine runs with (EngineSettings.as_used of those it was given).")
      .def_prop_ro("reintegrations", &Engine::reintegrations, "IMU intervals re-preintegrated so far")
      .def("finalize", &Engine::finalize, "Gauss-Newton until converged on the window (batch: the whole run).")
      .def("window_states", [](const Engine& e) {
        std::vector<std::tuple<std::int64_t, double, Mat3, Vec3, Vec3, Vec6>> out;
        for (const auto& s : e.window_states()) out.emplace_back(s.frame, s.t, s.x.R, s.x.v, s.x.p, s.bias);
        return out;
      });
}

}  // namespace slamlens::bindings
