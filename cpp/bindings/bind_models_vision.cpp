// Stereo rig, reprojection residual blocks and triangulation, into slamlens._core.models (from bind_models.cpp).
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "residual_block_methods.hpp"
#include "slamlens/models/landmark.hpp"
#include "slamlens/models/inverse_depth_transfer.hpp"
#include "slamlens/models/reprojection_residual.hpp"
#include "slamlens/models/smart_reprojection_residual.hpp"
#include "slamlens/models/stereo_rig.hpp"
#include "slamlens/models/triangulation.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace slamlens::bindings {

namespace {

using RowMatrixX2 = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;

manifold::Pose pose_from_matrix(const Mat4& T) { return {T.topLeftCorner<3, 3>(), T.topRightCorner<3, 1>()}; }

}  // namespace

void bind_models_vision(nb::module_& m) {
  nb::class_<models::StereoRig>(m, "StereoRig", "Two cameras with their T_BC (camera to body) extrinsics")
      .def(
          "__init__",
          [](models::StereoRig* self, const models::Camera& left, const Mat4& T_BC_left, const models::Camera& right,
             const Mat4& T_BC_right) {
            new (self) models::StereoRig(left, pose_from_matrix(T_BC_left), right, pose_from_matrix(T_BC_right));
          },
          "left"_a, "T_BC_left"_a, "right"_a, "T_BC_right"_a)
      .def_ro("left", &models::StereoRig::left)
      .def_ro("right", &models::StereoRig::right)
      .def_prop_ro("T_BC_left", [](const models::StereoRig& r) { return manifold::to_matrix(r.T_B_left); })
      .def_prop_ro("T_BC_right", [](const models::StereoRig& r) { return manifold::to_matrix(r.T_B_right); })
      .def_prop_ro("T_left_right", [](const models::StereoRig& r) { return manifold::to_matrix(r.T_left_right()); })
      .def_prop_ro("baseline", &models::StereoRig::baseline);

  auto rep = nb::class_<models::ReprojectionResidual>(
      m, "ReprojectionResidual",
      "Mono (1 camera) or stereo (2 cameras) reprojection residual; landmark 'world_point' (variables body, point3), "
      "'inverse_depth' (body, anchor body, inverse_depth) or 'inverse_depth_anchor_body' (inverse_depth)");
  rep.def(
         "__init__",
         [](models::ReprojectionResidual* self, const std::string& landmark, const std::string& body_kind,
            const std::vector<models::Camera>& cameras, const std::vector<Mat4>& T_BC, const RowMatrixX2& uv,
            double sigma_px, const Mat4& T_B_anchor, const std::string& anchor_kind) {
           const std::size_t n = cameras.size();
           if (T_BC.size() != n || static_cast<std::size_t>(uv.rows()) != n || n < 1 || n > 2) {
             throw std::invalid_argument("ReprojectionResidual: give 1 or 2 cameras, as many T_BC and uv rows");
           }
           models::CameraObservation obs[2];
           for (std::size_t k = 0; k < n; ++k) obs[k] = {cameras[k], pose_from_matrix(T_BC[k]), uv.row(k).transpose()};
           new (self) models::ReprojectionResidual(models::parse_landmark_model(landmark),
                                                 cost::parse_variable_kind(body_kind), obs, static_cast<int>(n),
                                                 sigma_px, pose_from_matrix(T_B_anchor),
                                                 anchor_kind.empty()
                                                     ? std::nullopt
                                                     : std::optional(cost::parse_variable_kind(anchor_kind)));
         },
         "landmark"_a, "body_kind"_a, "cameras"_a, "T_BC"_a, "uv"_a, "sigma_px"_a = 1.0,
         "T_B_anchor"_a = Mat4::Identity().eval(), "anchor_kind"_a = "",
         "anchor_kind: 'nav_state' or 'pose' (default: body_kind)");
  add_residual_block_methods(rep);
  add_to_problem_method(rep);

  nb::class_<models::TriangulationGate>(m, "TriangulationGate")
      .def(nb::init<>())
      .def_rw("min_parallax_deg", &models::TriangulationGate::min_parallax_deg)
      .def_rw("min_depth", &models::TriangulationGate::min_depth)
      .def_rw("max_depth", &models::TriangulationGate::max_depth)
      .def_rw("max_reprojection_px", &models::TriangulationGate::max_reprojection_px)
      .def_rw("max_iterations", &models::TriangulationGate::max_iterations);

  using SmartViewInput = std::tuple<std::vector<models::Camera>, std::vector<Mat4>, RowMatrixX2>;
  auto smart = nb::class_<models::SmartReprojectionResidual>(
      m, "SmartReprojectionResidual",
      "One landmark seen from several body states, eliminated inside the block (Forster et al. 2017's smart "
      "factor): residual N^T r over the body variables, N the left null space of the point Jacobian");
  smart
      .def(
          "__init__",
          [](models::SmartReprojectionResidual* self, const std::string& body_kind,
             const std::vector<SmartViewInput>& views, double sigma_px, const models::TriangulationGate& gate) {
            std::vector<models::SmartView> smart_views;
            for (const auto& [cameras, T_BC, uv] : views) {
              const std::size_t n = cameras.size();
              if (T_BC.size() != n || static_cast<std::size_t>(uv.rows()) != n || n < 1 || n > 2) {
                throw std::invalid_argument(
                    "SmartReprojectionResidual: each view gives 1 or 2 cameras, as many T_BC and uv rows");
              }
              models::SmartView v;
              v.num_cameras = static_cast<int>(n);
              for (std::size_t k = 0; k < n; ++k) {
                v.cameras[k] = {cameras[k], pose_from_matrix(T_BC[k]), uv.row(k).transpose()};
              }
              smart_views.push_back(v);
            }
            new (self) models::SmartReprojectionResidual(cost::parse_variable_kind(body_kind),
                                                         std::move(smart_views), sigma_px, gate);
          },
          "body_kind"_a, "views"_a, "sigma_px"_a, "gate"_a,
          "views: one (cameras, T_BC list, uv n x 2) per body variable, in variable order")
      .def(
          "triangulate_point",
          [](const models::SmartReprojectionResidual& b, const std::vector<Eigen::VectorXd>& values) {
            const std::vector<std::string> charts(values.size(), "traditional_global");
            const BlockInputs in = block_inputs(b, values, charts);
            return b.triangulate_point(in.values.data());
          },
          "values"_a, "the point triangulated from the body states (world frame)")
      .def(
          "view_residual",
          [](const models::SmartReprojectionResidual& b, const std::vector<Eigen::VectorXd>& values, int k,
             const Vec3& p_W) {
            const std::vector<std::string> charts(values.size(), "traditional_global");
            const BlockInputs in = block_inputs(b, values, charts);
            if (k < 0 || k >= b.num_variables()) {
              throw std::invalid_argument("view_residual: no view " + std::to_string(k));
            }
            Eigen::VectorXd r(b.view_rows(k));
            if (!b.view_residual(in.values.data(), k, p_W, r.data())) {
              throw std::invalid_argument("view_residual: the point does not project in view " + std::to_string(k));
            }
            return r;
          },
          "values"_a, "k"_a, "p_W"_a, "whitened reprojection residual of view k at a world point")
      .def_prop_ro("stacked_rows", &models::SmartReprojectionResidual::stacked_rows);
  add_residual_block_methods(smart);

  nb::class_<models::TriangulationResult>(m, "TriangulationResult")
      .def_prop_ro("status", [](const models::TriangulationResult& r) { return std::string(to_string(r.status)); })
      .def_prop_ro("ok", [](const models::TriangulationResult& r) { return r.status == models::TriangulationStatus::Ok; })
      .def_ro("point", &models::TriangulationResult::point)
      .def_ro("parallax_deg", &models::TriangulationResult::parallax_deg)
      .def_ro("max_reprojection_px", &models::TriangulationResult::max_reprojection_px)
      .def_ro("iterations", &models::TriangulationResult::iterations);

  m.def(
      "triangulate",
      [](const std::vector<models::Camera>& cameras, const std::vector<Mat4>& T_WC, const RowMatrixX2& uv,
         const models::TriangulationGate& gate) {
        if (T_WC.size() != cameras.size() || static_cast<std::size_t>(uv.rows()) != cameras.size()) {
          throw std::invalid_argument("triangulate: cameras, T_WC and uv rows must be as many as the views");
        }
        std::vector<models::TriangulationView> views;
        for (std::size_t k = 0; k < cameras.size(); ++k) {
          views.push_back({&cameras[k], pose_from_matrix(T_WC[k]), uv.row(k).transpose()});
        }
        return models::triangulate(views, gate);
      },
      "cameras"_a, "T_WC"_a, "uv"_a, "gate"_a,
      "multi-view triangulation: one camera, camera-to-world pose and pixel per view; point in the world frame");
  m.def("inverse_depth_from_point", &models::inverse_depth_from_point, "p_A"_a,
        "(x/z, y/z, 1/z) of a point in its anchor camera");
  m.def("point_from_inverse_depth", &models::point_from_inverse_depth, "inverse_depth"_a);
  m.def(
      "transfer_inverse_depth",
      [](const Vec3& l, const Mat4& T_W_source, const Mat4& T_W_target, const Mat4& T_BC) {
        const models::InverseDepthTransfer t = models::transfer_inverse_depth(
            l, pose_from_matrix(T_W_source), pose_from_matrix(T_W_target), pose_from_matrix(T_BC));
        return nb::make_tuple(t.ok, t.l, t.d_landmark, t.d_source, t.d_target);
      },
      "l_source"_a, "T_W_source"_a, "T_W_target"_a, "T_BC"_a,
      "(ok, l_target, d l_t/d l_s, d l_t/d source (dtheta, dp), d l_t/d target (dtheta, dp)): an inverse-depth "
      "landmark anchored in camera T_BC of body pose source, re-expressed in the same camera of body pose target; "
      "pose Jacobians in the traditional-global chart (R = exp(dtheta) R, p = p + dp)");
  m.def(
      "triangulate_stereo",
      [](const models::StereoRig& rig, const Vec2& uv_left, const Vec2& uv_right, const models::TriangulationGate& gate) {
        return models::triangulate_stereo(rig, uv_left, uv_right, gate);
      },
      "rig"_a, "uv_left"_a, "uv_right"_a, "gate"_a, "stereo triangulation; point in the left camera frame");
  m.def(
      "triangulate_stereo_matches",
      [](const models::StereoRig& rig, const models::PixelRows& uv_left, const models::PixelRows& uv_right,
         const models::TriangulationGate& gate) {
        std::vector<models::TriangulationResult> results;
        models::triangulate_stereo(rig, uv_left, uv_right, gate, &results);
        Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> points(uv_left.rows(), 3);
        std::vector<std::string> status(results.size());
        for (std::size_t i = 0; i < results.size(); ++i) {
          points.row(static_cast<Eigen::Index>(i)) = results[i].point.transpose();
          status[i] = models::to_string(results[i].status);
        }
        return std::make_pair(points, status);
      },
      "rig"_a, "uv_left"_a, "uv_right"_a, "gate"_a,
      "every stereo match of a frame (row i of uv_left with row i of uv_right, N x 2 pixels) in one call: "
      "(N x 3 points in the left camera frame, N statuses 'ok' or why the match was rejected)");
}

}  // namespace slamlens::bindings
