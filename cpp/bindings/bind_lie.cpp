#include <nanobind/eigen/dense.h>

#include "bindings.hpp"
#include "slamlens/lie/se23.hpp"

namespace nb = nanobind;

namespace slamlens::bindings {

void bind_lie(nb::module_& m) {
  m.def("so3_hat", &so3::hat, nb::arg("w"));
  m.def("so3_vee", &so3::vee, nb::arg("W"));
  m.def("so3_exp", &so3::exp, nb::arg("w"), "Exp: R^3 -> SO(3) (Rodrigues)");
  m.def("so3_log", &so3::log, nb::arg("R"), "Log: SO(3) -> R^3, angle in [0, pi]");
  m.def("so3_left_jacobian", &so3::left_jacobian, nb::arg("w"));
  m.def("so3_right_jacobian", &so3::right_jacobian, nb::arg("w"));
  m.def("so3_left_jacobian_inv", &so3::left_jacobian_inv, nb::arg("w"));
  m.def("so3_right_jacobian_inv", &so3::right_jacobian_inv, nb::arg("w"));

  m.def("se3_hat", &se3::hat, nb::arg("xi"));
  m.def("se3_vee", &se3::vee, nb::arg("X"));
  m.def("se3_exp", &se3::exp, nb::arg("xi"), "exp of xi = (phi, rho), 4x4");
  m.def("se3_log", &se3::log, nb::arg("T"));
  m.def("se3_inverse", &se3::inverse, nb::arg("T"));
  m.def("se3_adjoint", &se3::adjoint, nb::arg("T"));
  m.def("se3_act", &se3::act, nb::arg("T"), nb::arg("point"));
  m.def("se3_left_jacobian", &se3::left_jacobian, nb::arg("xi"));
  m.def("se3_right_jacobian", &se3::right_jacobian, nb::arg("xi"));
  m.def("se3_left_jacobian_inv", &se3::left_jacobian_inv, nb::arg("xi"));
  m.def("se3_right_jacobian_inv", &se3::right_jacobian_inv, nb::arg("xi"));

  m.def("se23_hat", &se23::hat, nb::arg("xi"));
  m.def("se23_vee", &se23::vee, nb::arg("X"));
  m.def("se23_exp", &se23::exp, nb::arg("xi"), "exp of xi = (dtheta, dv, dp), 5x5 (P2 eq. 23)");
  m.def("se23_log", &se23::log, nb::arg("X"));
  m.def("se23_inverse", &se23::inverse, nb::arg("X"));
  m.def("se23_adjoint", &se23::adjoint, nb::arg("X"));
  m.def("se23_left_jacobian", &se23::left_jacobian, nb::arg("xi"));
  m.def("se23_right_jacobian", &se23::right_jacobian, nb::arg("xi"));
  m.def("se23_left_jacobian_inv", &se23::left_jacobian_inv, nb::arg("xi"));
  m.def("se23_right_jacobian_inv", &se23::right_jacobian_inv, nb::arg("xi"));

  m.def("quat_to_rot", &quat_to_rot, nb::arg("q_wxyz"), "Hamilton quaternion (w, x, y, z) -> R");
  m.def("rot_to_quat", &rot_to_quat, nb::arg("R"), "R -> Hamilton quaternion (w, x, y, z), w >= 0");
  m.def("jpl_quat_to_rot", &jpl_quat_to_rot, nb::arg("q_xyzw"), "JPL quaternion (x, y, z, w) -> C (P1's formulas)");
  m.def("rot_to_jpl_quat", &rot_to_jpl_quat, nb::arg("C"));
}

}  // namespace slamlens::bindings
