// IMU preintegration and the IMU residual block, into slamlens._core.models (called from bind_models.cpp).
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/stl/string.h>

#include <stdexcept>

#include "residual_block_methods.hpp"
#include "slamlens/models/imu_residual.hpp"
#include "slamlens/cost/storage.hpp"
#include "slamlens/models/imu_preintegration.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace slamlens::bindings {

namespace {

using RowMatrixX3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

manifold::NavState nav_state_from_storage(const Eigen::VectorXd& s) {
  if (s.size() != 15) throw std::invalid_argument("a NavState is 15 doubles: R (column-major), v, p");
  return cost::load_nav_state(s.data());
}

}  // namespace

void bind_models_imu(nb::module_& m) {
  nb::class_<models::ImuNoise>(m, "ImuNoise",
                               "Continuous-time IMU noise densities (EuRoC imu0/sensor.yaml names, P2 Table 1 units)")
      .def(
          "__init__",
          [](models::ImuNoise* self, double gnd, double and_, double grw, double arw) {
            new (self) models::ImuNoise{gnd, and_, grw, arw};
            self->validate();
          },
          "gyroscope_noise_density"_a, "accelerometer_noise_density"_a, "gyroscope_random_walk"_a = 0.0,
          "accelerometer_random_walk"_a = 0.0)
      .def_rw("gyroscope_noise_density", &models::ImuNoise::gyro_noise_density)
      .def_rw("accelerometer_noise_density", &models::ImuNoise::accel_noise_density)
      .def_rw("gyroscope_random_walk", &models::ImuNoise::gyro_random_walk)
      .def_rw("accelerometer_random_walk", &models::ImuNoise::accel_random_walk);

  nb::class_<models::ImuPreintegration>(m, "ImuPreintegration",
                                        "Forster on-manifold preintegration with biases held at a linearization point")
      .def(
          "__init__",
          [](models::ImuPreintegration* self, const models::ImuNoise& noise, const Vec3& bias_gyro,
             const Vec3& bias_accel, const Vec3& gravity, std::size_t capacity, const std::string& scheme) {
            new (self) models::ImuPreintegration(noise, bias_gyro, bias_accel, gravity, capacity,
                                                 models::parse_imu_integration(scheme));
          },
          "noise"_a, "bias_gyro"_a, "bias_accel"_a, "gravity"_a = models::ImuPreintegration::default_gravity(),
          "capacity"_a = 512, "scheme"_a = "midpoint",
          "scheme: 'midpoint' (force at each step's mid attitude) or 'euler' (at its start, as Forster and GTSAM)")
      .def_prop_ro("scheme",
                   [](const models::ImuPreintegration& p) {
                     return p.scheme() == models::ImuIntegration::euler ? "euler" : "midpoint";
                   })
      .def("integrate", &models::ImuPreintegration::integrate, "dt"_a, "gyro"_a, "accel"_a)
      .def(
          "integrate_samples",
          [](models::ImuPreintegration& p, const Eigen::VectorXd& dt, const RowMatrixX3& gyro, const RowMatrixX3& accel) {
            if (gyro.rows() != accel.rows() || dt.size() != gyro.rows()) {
              throw std::invalid_argument("integrate_samples: dt (N), gyro (N x 3) and accel (N x 3) differ in N");
            }
            for (Eigen::Index k = 0; k < gyro.rows(); ++k) {
              p.integrate(dt(k), gyro.row(k).transpose(), accel.row(k).transpose());
            }
          },
          "dt"_a, "gyro"_a, "accel"_a, "integrate N samples: dt (N), gyro and accel (N x 3)")
      .def("reintegrate", &models::ImuPreintegration::reintegrate, "bias_gyro"_a, "bias_accel"_a)
      .def("reintegrate_if_far", &models::ImuPreintegration::reintegrate_if_far, "bias_gyro"_a, "bias_accel"_a,
           "gyro_threshold"_a, "accel_threshold"_a)
      .def_prop_ro("delta_R", &models::ImuPreintegration::delta_R)
      .def_prop_ro("delta_v", &models::ImuPreintegration::delta_v)
      .def_prop_ro("delta_p", &models::ImuPreintegration::delta_p)
      .def_prop_ro("delta_t", &models::ImuPreintegration::delta_t)
      .def_prop_ro("covariance", &models::ImuPreintegration::covariance,
                   "9 x 9 covariance of (dtheta, dv, dp) in the frame of keyframe i")
      .def_prop_ro("bias_random_walk_covariance", &models::ImuPreintegration::bias_random_walk_covariance)
      .def_prop_ro("d_R_d_bg", &models::ImuPreintegration::d_R_d_bg)
      .def_prop_ro("d_v_d_bg", &models::ImuPreintegration::d_v_d_bg)
      .def_prop_ro("d_v_d_ba", &models::ImuPreintegration::d_v_d_ba)
      .def_prop_ro("d_p_d_bg", &models::ImuPreintegration::d_p_d_bg)
      .def_prop_ro("d_p_d_ba", &models::ImuPreintegration::d_p_d_ba)
      .def_prop_ro("bias_gyro", &models::ImuPreintegration::bias_gyro)
      .def_prop_ro("bias_accel", &models::ImuPreintegration::bias_accel)
      .def_prop_ro("gravity", &models::ImuPreintegration::gravity)
      .def_prop_ro("num_samples", &models::ImuPreintegration::num_samples)
      .def("corrected_delta_R", &models::ImuPreintegration::corrected_delta_R, "bias_gyro"_a)
      .def("corrected_delta_v", &models::ImuPreintegration::corrected_delta_v, "bias_gyro"_a, "bias_accel"_a)
      .def("corrected_delta_p", &models::ImuPreintegration::corrected_delta_p, "bias_gyro"_a, "bias_accel"_a)
      .def(
          "predict",
          [](const models::ImuPreintegration& p, const Eigen::VectorXd& x_i, const Vec3& bg, const Vec3& ba) {
            Eigen::VectorXd out(15);
            cost::store_nav_state(p.predict(nav_state_from_storage(x_i), bg, ba), out.data());
            return out;
          },
          "x_i"_a, "bias_gyro"_a, "bias_accel"_a, "predicted NavState storage (15) at j from storage x_i");

  auto imu = nb::class_<models::ImuResidual>(
      m, "ImuResidual",
      "15-dim IMU residual between (NavState_i, Bias_i, NavState_j, Bias_j): convention 'traditional' (P2 eq. 35) or "
      "'right_invariant' (P2 eq. 50); jacobians 'exact' or 'identity' (P2 eq. 25)");
  imu.def(
         "__init__",
         [](models::ImuResidual* self, const models::ImuPreintegration& p, const std::string& convention,
            const std::string& jacobians, const Eigen::VectorXd& reference_x_i) {
           new (self) models::ImuResidual(p, models::parse_imu_error_convention(convention),
                                        models::parse_imu_jacobian_mode(jacobians), nav_state_from_storage(reference_x_i));
         },
         "preintegration"_a, "convention"_a, "jacobians"_a = "exact", "reference_x_i"_a)
      .def("reweight",
           [](models::ImuResidual& r, const Eigen::VectorXd& x_i) { r.reweight(nav_state_from_storage(x_i)); }, "x_i"_a)
      .def(
          "reintegrate_if_far",
          [](models::ImuResidual& r, const Vec6& bias, double gt, double at) { return r.reintegrate_if_far(bias.data(), gt, at); },
          "bias"_a, "gyro_threshold"_a, "accel_threshold"_a)
      .def_prop_ro("preintegration", &models::ImuResidual::preintegration)
      .def_prop_ro("sqrt_information_nav", &models::ImuResidual::sqrt_information_nav)
      .def_prop_ro("sqrt_information_bias", &models::ImuResidual::sqrt_information_bias);
  add_residual_block_methods(imu);
  add_to_problem_method(imu);
}

}  // namespace slamlens::bindings
