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

// D = d((x [+] d) [-] x0) / dd at d = 0, tangent_dim x tangent_dim, column-major into `jacobian`.
// It is the identity at x = x0; priors r = S (x [-] x0) use it for their Jacobian S D.
//   traditional global rotation: J_l^{-1}(e), e = log(R R0^T);  local: J_r^{-1}(e), e = log(R0^T R);
//   right-invariant SE(3) / SE_2(3): J_l^{-1}(xi), xi = log(X X0^{-1});  vectors and Pose2: identity.
void storage_minus_jacobian(VariableKind kind, manifold::ChartKind chart, const double* x, const double* x0,
                            double* jacobian);

}  // namespace slamlens::cost
