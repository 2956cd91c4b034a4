#pragma once
// Cholesky factorization H = U^T U inside H's envelope (profile): column j of the upper triangle is nonzero only
// from row f(j) to j, and the factor has no fill outside that envelope (George & Liu, "Computer Solution of Large
// Sparse Positive Definite Systems", ch. 4). A batch's reduced system, ordered by time, is block-banded (the band
// is the co-visibility of the states), so the envelope is the band and the factorization costs n b^2 -- done here
// by dense panels (Eigen's LLT, triangular-solve and rank-update kernels) in one n x n buffer, left-looking so
// that a long track only widens its own panel, instead of scalar sparse elimination.
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

namespace slamlens::solve {

class EnvelopeCholesky {
 public:
  // Estimated multiply-adds of factorizing H_upper (compressed, upper triangle), panel by panel.
  static double flops(const Eigen::SparseMatrix<double>& H_upper);
  // Factorizes; false if a pivot fails U_ii^2 > tolerance * H_ii (or H is not positive definite): then
  // failed_pivots() lists the unknowns.
  bool compute(const Eigen::SparseMatrix<double>& H_upper, double tolerance);
  const std::vector<int>& failed_pivots() const { return failed_; }
  // x = H^{-1} b (columns of b).
  Eigen::MatrixXd solve(const Eigen::MatrixXd& b) const;

 private:
  Eigen::MatrixXd U_;
  std::vector<int> first_;  // first nonzero row of each column (upper triangle)
  std::vector<int> failed_;
};

}  // namespace slamlens::solve
