#include <nanobind/eigen/dense.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>

#include <stdexcept>
#include <string>

#include "bindings.hpp"
#include "slamlens/manifold/nav_state.hpp"
#include "slamlens/manifold/pose.hpp"
#include "slamlens/manifold/product_chart.hpp"
#include "slamlens/manifold/vector_chart.hpp"
#include "slamlens/manifold/chart_jacobians.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace slamlens::bindings {

using manifold::ChartKind;

namespace {

// Python sees charts by kind name; the C++ chart objects are constructed per call (they are one enum wide).
struct PyNavStateChart {
  manifold::NavStateChart chart;
  explicit PyNavStateChart(const std::string& kind) { chart.kind = manifold::parse_chart_kind(kind); }
};

// P2's 15-dim navigation error (dtheta, dv, dp, db_g, db_a): the NavState chart of the given kind times the
// additive bias chart.
struct PyNavBiasChart {
  manifold::ProductChart<manifold::NavStateChart, manifold::BiasChart> chart;
  explicit PyNavBiasChart(const std::string& kind) { std::get<0>(chart.charts).kind = manifold::parse_chart_kind(kind); }
};

Vec15 checked_delta15(const Eigen::VectorXd& d) {
  if (d.size() != 15) {
    throw std::invalid_argument("delta has shape (" + std::to_string(d.size()) + ",), expected (15,)");
  }
  return d;
}

struct PyPoseChart {
  manifold::PoseChart chart;
  explicit PyPoseChart(const std::string& kind) { chart.kind = manifold::parse_chart_kind(kind); }
};

}  // namespace

void bind_manifold(nb::module_& m) {
  nb::class_<PyNavStateChart>(m, "NavStateChart",
                              "Chart of NavState (R, v, p); tangent (dtheta, dv, dp). kind: traditional_global, "
                              "traditional_local or right_invariant.")
      .def(nb::init<const std::string&>(), "kind"_a)
      .def_prop_ro("kind", [](const PyNavStateChart& c) { return std::string(manifold::to_string(c.chart.kind)); })
      .def_prop_ro("dim", [](const PyNavStateChart&) { return 9; })
      .def(
          "plus",
          [](const PyNavStateChart& c, const Mat3& R, const Vec3& v, const Vec3& p, const Vec9& d) {
            const manifold::NavState x = c.chart.plus({R, v, p}, d);
            return std::make_tuple(x.R, x.v, x.p);
          },
          "R"_a, "v"_a, "p"_a, "delta"_a, "x [+] delta -> (R, v, p)")
      .def(
          "minus",
          [](const PyNavStateChart& c, const Mat3& Ra, const Vec3& va, const Vec3& pa, const Mat3& Rb,
             const Vec3& vb, const Vec3& pb) { return c.chart.minus({Ra, va, pa}, {Rb, vb, pb}); },
          "Ra"_a, "va"_a, "pa"_a, "Rb"_a, "vb"_a, "pb"_a, "a [-] b -> delta (9,)");

  nb::class_<PyNavBiasChart>(m, "NavBiasChart",
                             "P2's 15-dim navigation error (dtheta, dv, dp, db_g, db_a): NavState chart of the given "
                             "kind times the additive bias chart.")
      .def(nb::init<const std::string&>(), "kind"_a)
      .def_prop_ro("kind",
                   [](const PyNavBiasChart& c) { return std::string(manifold::to_string(std::get<0>(c.chart.charts).kind)); })
      .def_prop_ro("dim", [](const PyNavBiasChart&) { return 15; })
      .def(
          "plus",
          [](const PyNavBiasChart& c, const Mat3& R, const Vec3& v, const Vec3& p, const Vec6& b,
             const Eigen::VectorXd& d) {
            const auto x = c.chart.plus({manifold::NavState{R, v, p}, b}, checked_delta15(d));
            const manifold::NavState& n = std::get<0>(x);
            return std::make_tuple(n.R, n.v, n.p, Vec6(std::get<1>(x)));
          },
          "R"_a, "v"_a, "p"_a, "b"_a, "delta"_a, "x [+] delta -> (R, v, p, b)")
      .def(
          "minus",
          [](const PyNavBiasChart& c, const Mat3& Ra, const Vec3& va, const Vec3& pa, const Vec6& ba, const Mat3& Rb,
             const Vec3& vb, const Vec3& pb, const Vec6& bb) {
            return Vec15(c.chart.minus({manifold::NavState{Ra, va, pa}, ba}, {manifold::NavState{Rb, vb, pb}, bb}));
          },
          "Ra"_a, "va"_a, "pa"_a, "ba"_a, "Rb"_a, "vb"_a, "pb"_a, "bb"_a, "a [-] b -> delta (15,)");

  nb::class_<PyPoseChart>(m, "PoseChart", "Chart of Pose (R, p); tangent (dtheta, dp).")
      .def(nb::init<const std::string&>(), "kind"_a)
      .def_prop_ro("kind", [](const PyPoseChart& c) { return std::string(manifold::to_string(c.chart.kind)); })
      .def_prop_ro("dim", [](const PyPoseChart&) { return 6; })
      .def(
          "plus",
          [](const PyPoseChart& c, const Mat3& R, const Vec3& p, const Vec6& d) {
            const manifold::Pose x = c.chart.plus({R, p}, d);
            return std::make_tuple(x.R, x.p);
          },
          "R"_a, "p"_a, "delta"_a)
      .def(
          "minus",
          [](const PyPoseChart& c, const Mat3& Ra, const Vec3& pa, const Mat3& Rb, const Vec3& pb) {
            return c.chart.minus({Ra, pa}, {Rb, pb});
          },
          "Ra"_a, "pa"_a, "Rb"_a, "pb"_a);

  m.def(
      "nav_chart_to_global",
      [](const std::string& kind, const Mat3& R, const Vec3& v, const Vec3& p) {
        return manifold::nav_chart_to_global(manifold::parse_chart_kind(kind), {R, v, p});
      },
      "kind"_a, "R"_a, "v"_a, "p"_a,
      "9x9 J with d_global = J d_chart at the NavState (R, v, p), tangent (dtheta, dv, dp): the first-order change "
      "of chart of manifold/chart_jacobians.hpp (right-invariant: P2 eq. 21 to first order)");
  m.def(
      "nav_global_to_chart",
      [](const std::string& kind, const Mat3& R, const Vec3& v, const Vec3& p) {
        return manifold::nav_global_to_chart(manifold::parse_chart_kind(kind), {R, v, p});
      },
      "kind"_a, "R"_a, "v"_a, "p"_a, "the inverse of nav_chart_to_global: d_chart = J d_global");
}

}  // namespace slamlens::bindings
