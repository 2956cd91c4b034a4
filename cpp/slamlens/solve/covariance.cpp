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
  step_factor_valid_ = false;
  equations_.reset(problem, o, /*dense=*/true);
  equations_.accumulate(problem, o, linearizer_, nullptr, /*want_cost=*/false);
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
  step_factor_valid_ = false;
  equations_.reset(problem, o, dense);
  equations_.accumulate(problem, o, linearizer_, nullptr, /*want_cost=*/false);
  equations_.schur_eliminate_landmarks(o, options_.rank_tolerance);
  equations_.factorize(o, options_.rank_tolerance, "covariance recovery");
  return equations_.reduced_inverse_block(columns);
}

Eigen::MatrixXd Solver::step_covariance(const cost::Problem& problem, const std::vector<cost::VariableId>& ids) {
  if (step_factor_valid_ && problem.instance_id() == cached_problem_ &&
      problem.structure_version() == cached_version_) {
    std::vector<int> columns;
    bool reduced = true;
    for (cost::VariableId id : ids) {
      const int s = ordering_.find(id);
      reduced = reduced && s >= 0 && s != Ordering::kNoColumn;
      if (!reduced) break;
      for (int k = 0; k < ordering_.reduced_dim[s]; ++k) columns.push_back(ordering_.reduced_offset[s] + k);
    }
    if (reduced) return equations_.reduced_inverse_block(columns);
  }
  return covariance(problem, ids);
}

}  // namespace slamlens::solve
