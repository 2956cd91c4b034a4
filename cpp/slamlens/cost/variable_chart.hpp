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

}  // namespace slamlens::cost
