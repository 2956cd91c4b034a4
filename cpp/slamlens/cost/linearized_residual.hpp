#pragma once
// A residual frozen at its linearization: the block replaced by the linear residual
//     r(x) = r(x*) + sum_k J_k (x_k [-] x_k*)        (whitened, times sqrt(w) of its robust loss at x*),
// J_k as ResidualLinearizer evaluates it (at the first estimate where the variable has one), kept as a
// LinearPriorResidual (R = the stacked J_k, r0 = r(x*)). x_k* is the variable's first estimate where it has one
// (r0 moved there to first order), else its current value: the linearization point Solver::marginalize gives its
// blanket, so that eliminating variables from frozen residuals later gives the prior that eliminating them from
// the originals gives now (the Schur complement of residuals linear in the tangent does not depend on when it is
// taken). A marginalization's prior is the same residual with its rows combined, which couples every variable it
// holds; frozen one by one, the residuals keep their sparsity (each view still touches one landmark).
#include <memory>

#include "slamlens/cost/linear_prior.hpp"
#include "slamlens/cost/problem.hpp"

namespace slamlens::cost {

// The frozen residual of `residual` at the problem's current values, its Jacobian fixed (R_k at any value) or
// not as a marginalization prior's; nullptr when the block is not defined there (a marginalization skips it too).
std::unique_ptr<LinearPriorResidual> linearized_residual(const Problem& problem, const Residual& residual,
                                                         bool fixed_jacobian);

}  // namespace slamlens::cost
