#pragma once
// Diagonally pivoted Cholesky of a symmetric positive semidefinite H (Higham, "Accuracy and Stability of Numerical
// Algorithms", 2nd ed., Alg. 10.14): P H P^T = R^T R with R (rank x n) upper trapezoidal, stopping when the largest
// remaining Schur-complement diagonal is at most `tolerance` times H's largest diagonal. The dropped part is that
// PSD remainder, so R^T R = P H P^T up to it. Used for the square root of a semidefinite marginalization prior,
// where an eigendecomposition would cost ten times more.
#include <vector>

#include <Eigen/Core>

namespace slamlens::solve {

struct PivotedCholesky {
  Eigen::MatrixXd R;      // rank x n, in pivoted column order
  std::vector<int> perm;  // column j of R belongs to row/column perm[j] of H
  int rank = 0;
  // The largest remaining diagonal when the factorization stopped (<= tolerance x largest diagonal), or the most
  // negative one if H was found indefinite.
  double remainder = 0.0;
};

// Returns false if H is indefinite beyond round-off: a remaining diagonal below -indefinite_tolerance x the largest.
bool pivoted_cholesky(const Eigen::MatrixXd& H, double tolerance, double indefinite_tolerance, PivotedCholesky& out);

}  // namespace slamlens::solve
