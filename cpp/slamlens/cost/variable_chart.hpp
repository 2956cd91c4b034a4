#pragma once
// x [+] d and a [-] b on a variable's raw storage, for any kind and chart (variable_kind.hpp layouts).
// This is what a solver applies after a Gauss-Newton step and what a linear prior evaluates (x [-] x*).
#include "slamlens/cost/storage.hpp"
#include "slamlens/cost/variable_kind.hpp"

namespace slamlens::cost {

// out = x [+] delta; out may alias x.
void storage_plus(VariableKind kind, manifold::ChartKind chart, const double* x, const double* delta, double* out);
// delta = a [-] b.
void storage_minus(VariableKind kind, manifold::ChartKind chart, const double* a, const double* b, double* delta);

// D = d((x [+] d) [-] x0) / dd at d = 0, tangent_dim x tangent_dim, column-major into `jacobian`
// (manifold/chart_jacobians.hpp for NavState and Pose; the identity for vectors and Pose2).
void storage_minus_jacobian(VariableKind kind, manifold::ChartKind chart, const double* x, const double* x0,
                            double* jacobian);

}  // namespace slamlens::cost
