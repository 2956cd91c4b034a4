#include <nanobind/eigen/dense.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>

#include "bindings.hpp"
#include "slamlens/manifold/nav_state.hpp"
#include "slamlens/manifold/pose.hpp"
#include "slamlens/manifold/vector_chart.hpp"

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
}

}  // namespace slamlens::bindings
