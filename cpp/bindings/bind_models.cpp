#include <nanobind/eigen/dense.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>

#include <stdexcept>

#include "bindings.hpp"
#include "slamlens/models/camera.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace slamlens::bindings {

using RowMatrixX3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using RowMatrixX2 = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;
using BoolVector = Eigen::Matrix<bool, Eigen::Dynamic, 1>;

// The rest of the models submodule, one file per job.
void bind_models_imu(nb::module_& m);
void bind_models_vision(nb::module_& m);

void bind_models(nb::module_& m) {
  nb::class_<models::Camera>(m, "Camera",
                             "Pinhole camera with 'none', 'radial-tangential' (k1 k2 p1 p2) or 'equidistant' (k1..k4) "
                             "distortion.")
      .def(
          "__init__",
          [](models::Camera* self, const Vec4& intrinsics, const std::string& distortion_model, const Vec4& distortion,
             int width, int height) {
            new (self) models::Camera(intrinsics(0), intrinsics(1), intrinsics(2), intrinsics(3),
                                      models::parse_distortion(distortion_model), distortion, width, height);
          },
          "intrinsics"_a, "distortion_model"_a, "distortion"_a, "width"_a, "height"_a)
      .def_prop_ro("intrinsics",
                   [](const models::Camera& c) { return Vec4(c.fx(), c.fy(), c.cx(), c.cy()); })
      .def_prop_ro("distortion_model", [](const models::Camera& c) { return std::string(to_string(c.distortion())); })
      .def_prop_ro("distortion", &models::Camera::coefficients)
      .def_prop_ro("width", &models::Camera::width)
      .def_prop_ro("height", &models::Camera::height)
      .def(
          "project",
          [](const models::Camera& c, const RowMatrixX3& points) {
            RowMatrixX2 uv(points.rows(), 2);
            BoolVector valid(points.rows());
            for (Eigen::Index i = 0; i < points.rows(); ++i) {
              Vec2 pix;
              valid(i) = c.project(points.row(i).transpose(), &pix);
              if (!valid(i)) pix.setConstant(std::nan(""));
              uv.row(i) = pix.transpose();
            }
            return std::make_tuple(uv, valid);
          },
          "points_C"_a, "N x 3 points in the camera frame -> (N x 2 pixels, N valid flags); NaN where invalid")
      .def(
          "project_jacobian",
          [](const models::Camera& c, const Vec3& p) {
            Vec2 uv;
            Mat23 J;
            if (!c.project(p, &uv, &J)) throw std::invalid_argument("point is not in front of the camera");
            return J;
          },
          "point_C"_a, "2 x 3 Jacobian of the pixel w.r.t. the point in the camera frame")
      .def(
          "unproject",
          [](const models::Camera& c, const RowMatrixX2& uv) {
            RowMatrixX3 rays(uv.rows(), 3);
            for (Eigen::Index i = 0; i < uv.rows(); ++i) {
              const Vec2 xy = c.unproject(uv.row(i).transpose());
              rays.row(i) << xy.x(), xy.y(), 1.0;
            }
            return rays;
          },
          "uv"_a, "N x 2 pixels -> N x 3 rays (x, y, 1) in the camera frame")
      .def("in_image", &models::Camera::in_image, "uv"_a, "border"_a = 0.0);
  bind_models_imu(m);
  bind_models_vision(m);
}

}  // namespace slamlens::bindings
