#pragma once
// A change of variables inside a linear prior r = R (x [-] x*) + r0 (linear_prior.hpp), first order at x*.
//
// When a variable x_k is re-parameterized -- its old error is a function of new variables,
//     delta_k = x_k,old [-] x_k,old*  =  sum_j A_j (x_j [-] x_j*)  + O(|delta|^2),
// with x_k's own new error among the x_j -- the prior becomes r = R T (x [-] x*) + r0 in the new variables, T the
// identity except for the rows of delta_k, which hold the A_j. That is exact to first order at the linearization
// point: same residual there (r0), same Jacobian up to the chain rule, so the same Gauss-Newton step and the same
// information on every variable the substitution does not touch (P1 Thm 4.1/4.2 are invariant to an invertible
// change of variables). Only the columns of x_k and of its x_j change: R' and Lambda' = T^T Lambda T are low-rank
// updates of R and Lambda = R^T R (O(dim K * d) per substitution, never a full product). Variables the prior did
// not hold yet (an x_j new to it) are appended with zero columns first.
//
// Used to re-anchor an inverse-depth landmark that is already in a marginalization prior when its anchor state
// leaves the window (estimators/landmark_reanchoring.hpp).
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "slamlens/cost/linear_prior.hpp"
#include "slamlens/cost/problem.hpp"

namespace slamlens::cost {

struct PriorSubstitution {
  VariableId variable = 0;                  // x_k: keeps its id and kind, gets a new parameterization
  std::vector<double> linearization_point;  // x_k*, in the new parameterization (storage)
  // (x_j, A_j = d delta_k / d delta_j at x*), tangent_dim(x_k) x tangent_dim(x_j) each; x_j may be x_k itself.
  std::vector<std::pair<VariableId, Eigen::MatrixXd>> terms;
};

struct PriorVariable {
  VariableId id = 0;
  VariableKind kind = VariableKind::Point3;
  std::vector<double> linearization_point;  // storage
};

// The prior over `variables` (its block's order) after the substitutions, over `variables` followed by `added`
// (written to *new_variables). A substituted x_k may not be an x_j of another substitution (their T would not
// commute); every x_j must be in the prior or in `added`. Throws std::invalid_argument otherwise.
std::unique_ptr<LinearPriorResidual> substitute_in_prior(const LinearPriorResidual& prior,
                                                         const std::vector<VariableId>& variables,
                                                         const std::vector<PriorVariable>& added,
                                                         const std::vector<PriorSubstitution>& substitutions,
                                                         std::vector<VariableId>* new_variables);

// The same on a problem's prior residual: it is replaced by the substituted one (a new residual id, returned).
ResidualId substitute_in_prior(Problem& problem, ResidualId prior, const std::vector<PriorVariable>& added,
                               const std::vector<PriorSubstitution>& substitutions);

}  // namespace slamlens::cost
