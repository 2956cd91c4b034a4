#include "slamlens/solve/pivoted_cholesky.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace slamlens::solve {

// Right-looking on the lower triangle of A (column-major): column k of L = R^T is contiguous, and the trailing
// update A22 -= l l^T touches one triangle, a contiguous axpy per column -- half the products of updating the full
// symmetric block, none of them through strided rows. Each entry gets the same products in the same order as
// with the full block, so the factor is the same to the bit. A symmetric interchange of k and j on the lower
// triangle (LAPACK dpstf2): the diagonals, the finished rows of L, and the entries between them.
bool pivoted_cholesky(const Eigen::MatrixXd& H, double tolerance, double indefinite_tolerance, PivotedCholesky& out) {
  const Eigen::Index n = H.rows();
  Eigen::MatrixXd A = H;  // lower triangle: the Schur complement still to factor; left of it, the columns of L
  out.perm.resize(n);
  std::iota(out.perm.begin(), out.perm.end(), 0);
  out.rank = 0;
  out.remainder = 0.0;
  const double top = n > 0 ? std::max(H.diagonal().maxCoeff(), 1e-300) : 1.0;
  Eigen::Index k = 0;
  for (; k < n; ++k) {
    Eigen::Index j = 0;
    const double pivot = A.diagonal().tail(n - k).maxCoeff(&j);
    j += k;
    const double lowest = A.diagonal().tail(n - k).minCoeff();
    if (lowest < -indefinite_tolerance * top) {
      out.remainder = lowest;
      return false;
    }
    if (pivot <= tolerance * top) {
      out.remainder = pivot;
      break;
    }
    if (j != k) {
      std::swap(A(k, k), A(j, j));
      A.row(k).head(k).swap(A.row(j).head(k));
      for (Eigen::Index i = k + 1; i < j; ++i) std::swap(A(i, k), A(j, i));
      A.col(k).tail(n - j - 1).swap(A.col(j).tail(n - j - 1));
      std::swap(out.perm[k], out.perm[j]);
    }
    const double r = std::sqrt(pivot);
    const Eigen::Index m = n - k - 1;
    A(k, k) = r;
    A.col(k).tail(m) /= r;
    for (Eigen::Index c = k + 1; c < n; ++c) {
      A.col(c).tail(n - c).noalias() -= A(c, k) * A.col(k).tail(n - c);
    }
    out.rank = static_cast<int>(k + 1);
  }
  out.R.setZero(out.rank, n);
  for (Eigen::Index c = 0; c < out.rank; ++c) out.R.row(c).tail(n - c) = A.col(c).tail(n - c).transpose();
  return true;
}

}  // namespace slamlens::solve
