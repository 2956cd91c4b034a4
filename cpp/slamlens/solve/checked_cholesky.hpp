#pragma once
// Cholesky factorizations that refuse (near-)singular systems instead of returning huge or NaN steps.
// A pivot counts as singular when the conditional information of an unknown given the ones before it is at most
// `tolerance` times its own diagonal entry, L_ii^2 <= tolerance * H_ii: scale-free per unknown. The variables
// to blame are then found from the near-null eigenvectors of H (dense) or the singular pivots (sparse).
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/SparseCholesky>

#include "slamlens/cost/problem.hpp"

namespace slamlens::solve {

// Factorizes H (upper triangle read) into `llt`; throws RankDeficientError naming variables by row owner.
void checked_llt(const Eigen::MatrixXd& H, const std::vector<cost::VariableId>& row_owner, double tolerance,
                 const std::string& context, Eigen::LLT<Eigen::MatrixXd, Eigen::Upper>& llt);

// analyze = false reuses the symbolic factorization (fill-reducing ordering) of the previous call: only valid
// when H has the same sparsity pattern.
void checked_ldlt(const Eigen::SparseMatrix<double>& H_upper, const std::vector<cost::VariableId>& row_owner,
                  double tolerance, const std::string& context,
                  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Upper>& ldlt, bool analyze = true);

// The variables carrying the (relatively) near-null eigenvectors of a symmetric H (upper triangle read).
std::vector<cost::VariableId> null_space_variables(const Eigen::MatrixXd& H,
                                                   const std::vector<cost::VariableId>& row_owner,
                                                   double tolerance);

}  // namespace slamlens::solve
