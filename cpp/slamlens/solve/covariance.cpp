// Solver::information and Solver::covariance: J^T J over all free variables at the current values (P1 Thm 4.1:
// Sigma = (J^T J)^{-1}), and the blocks of its inverse for chosen variables, solved column by column so that
// batch-sized problems never form the dense inverse; landmarks are Schur-eliminated first unless asked for.
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/SparseCholesky>

#include "slamlens/solve/checked_cholesky.hpp"
#include "slamlens/solve/solver.hpp"

namespace slamlens::solve {

Eigen::MatrixXd Solver::information(const cost::Problem& problem, std::vector<cost::VariableId>* ids,
                                    std::vector<int>* offsets) {
  const Ordering& o = free_ordering(problem, /*schur=*/false);
  equations_.reset(problem, o, /*dense=*/true);
  equations_.accumulate(problem, o, linearizer_);
  if (ids) *ids = o.reduced;
  if (offsets) *offsets = o.reduced_offset;
  return equations_.reduced_H_full();
}

Eigen::MatrixXd Solver::covariance(const cost::Problem& problem, const std::vector<cost::VariableId>& ids) {
  // When no landmark is asked for, the inverse of the landmark-eliminated (Schur) system is already the
  // marginal covariance of the reduced variables, at a fraction of the cost.
  bool wants_landmark = false;
  for (cost::VariableId id : ids) {
    const cost::VariableKind k = problem.variable(id).kind;
    wants_landmark = wants_landmark || k == cost::VariableKind::Point3 || k == cost::VariableKind::InverseDepth;
  }
  const Ordering& o = free_ordering(problem, options_.schur_landmarks && !wants_landmark);
  std::vector<int> columns;
  for (cost::VariableId id : ids) {
    const int s = o.find(id);
    if (s < 0 || s == Ordering::kNoColumn) {
      throw std::invalid_argument("covariance: variable " + std::to_string(id) +
                                  " is fixed, unknown or touched by no residual");
    }
    for (int k = 0; k < o.reduced_dim[s]; ++k) columns.push_back(o.reduced_offset[s] + k);
  }
  const bool dense = o.reduced_size <= options_.dense_limit;
  equations_.reset(problem, o, dense);
  equations_.accumulate(problem, o, linearizer_);
  equations_.schur_eliminate_landmarks(o, options_.rank_tolerance);
  const int n = o.reduced_size;
  Eigen::MatrixXd E = Eigen::MatrixXd::Zero(n, static_cast<Eigen::Index>(columns.size()));
  for (std::size_t j = 0; j < columns.size(); ++j) E(columns[j], j) = 1.0;
  Eigen::MatrixXd X;
  const std::vector<cost::VariableId> owner = o.reduced_row_owner();
  if (dense) {
    Eigen::LLT<Eigen::MatrixXd, Eigen::Upper> llt;
    checked_llt(equations_.reduced_H(), owner, options_.rank_tolerance, "covariance recovery", llt);
    X = llt.solve(E);
  } else {
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Upper> ldlt;
    checked_ldlt(equations_.reduced_H_sparse(), owner, options_.rank_tolerance, "covariance recovery", ldlt);
    X = ldlt.solve(E);
  }
  Eigen::MatrixXd Sigma(columns.size(), columns.size());
  for (std::size_t i = 0; i < columns.size(); ++i) Sigma.row(i) = X.row(columns[i]);
  return 0.5 * (Sigma + Sigma.transpose());
}

}  // namespace slamlens::solve
