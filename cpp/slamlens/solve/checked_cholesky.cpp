#include "slamlens/solve/checked_cholesky.hpp"

#include <algorithm>
#include <map>
#include <set>

#include <Eigen/Eigenvalues>

#include "slamlens/solve/errors.hpp"

namespace slamlens::solve {

std::vector<cost::VariableId> null_space_variables(const Eigen::MatrixXd& H,
                                                   const std::vector<cost::VariableId>& row_owner,
                                                   double tolerance) {
  const Eigen::MatrixXd full = H.selfadjointView<Eigen::Upper>();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(full);
  const Eigen::VectorXd& lambda = eig.eigenvalues();
  const double scale = std::max(full.diagonal().cwiseAbs().maxCoeff(), 1e-300);
  std::set<cost::VariableId> blamed;
  for (Eigen::Index k = 0; k < lambda.size(); ++k) {
    // Singular or negative directions; tolerance relative to the largest diagonal entry, with some slack since
    // eigenvalues are not pivots.
    if (lambda(k) > 10.0 * tolerance * scale && lambda(k) > 0.0) continue;
    std::map<cost::VariableId, double> weight;
    for (Eigen::Index i = 0; i < lambda.size(); ++i) weight[row_owner[i]] += eig.eigenvectors()(i, k) * eig.eigenvectors()(i, k);
    double top = 0.0;
    for (const auto& [id, w] : weight) top = std::max(top, w);
    for (const auto& [id, w] : weight) {
      if (w >= 0.25 * top) blamed.insert(id);
    }
  }
  return {blamed.begin(), blamed.end()};
}

void checked_llt(const Eigen::MatrixXd& H, const std::vector<cost::VariableId>& row_owner, double tolerance,
                 const std::string& context, Eigen::LLT<Eigen::MatrixXd, Eigen::Upper>& llt) {
  llt.compute(H);
  bool ok = llt.info() == Eigen::Success;
  if (ok) {
    const auto U = llt.matrixU();
    for (Eigen::Index i = 0; i < H.rows() && ok; ++i) {
      const double pivot = U(i, i) * U(i, i);
      ok = std::isfinite(pivot) && pivot > tolerance * H(i, i);
    }
  }
  if (ok) return;
  std::vector<cost::VariableId> blamed = null_space_variables(H, row_owner, tolerance);
  if (blamed.empty()) {  // ill-conditioned rather than singular: blame the first failing pivot's owner
    blamed.assign(row_owner.begin(), row_owner.end());
    std::sort(blamed.begin(), blamed.end());
    blamed.erase(std::unique(blamed.begin(), blamed.end()), blamed.end());
  }
  throw RankDeficientError(context, blamed);
}

void checked_ldlt(const Eigen::SparseMatrix<double>& H_upper, const std::vector<cost::VariableId>& row_owner,
                  double tolerance, const std::string& context,
                  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Upper>& ldlt, bool analyze) {
  if (analyze) ldlt.analyzePattern(H_upper);
  ldlt.factorize(H_upper);
  std::set<cost::VariableId> blamed;
  const bool factored = ldlt.info() == Eigen::Success;
  if (factored) {
    const Eigen::VectorXd D = ldlt.vectorD();
    const auto& pinv = ldlt.permutationPinv().indices();
    for (Eigen::Index k = 0; k < D.size(); ++k) {
      const Eigen::Index i = pinv(k);  // LDLT factors P H P^T; entry k of D belongs to unknown P^{-1}(k)
      if (!(D(k) > tolerance * H_upper.coeff(i, i))) blamed.insert(row_owner[i]);
    }
  }
  if (factored && blamed.empty()) return;
  if (!factored && H_upper.rows() <= 2000) {
    // SimplicialLDLT stops at an exactly zero pivot; find the culprits from the dense eigenvectors instead.
    const std::vector<cost::VariableId> v = null_space_variables(Eigen::MatrixXd(H_upper), row_owner, tolerance);
    blamed.insert(v.begin(), v.end());
  }
  if (blamed.empty()) blamed.insert(row_owner.begin(), row_owner.end());
  throw RankDeficientError(context, {blamed.begin(), blamed.end()});
}

}  // namespace slamlens::solve
