#include "slamlens/solve/pivoted_cholesky.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace slamlens::solve {

bool pivoted_cholesky(const Eigen::MatrixXd& H, double tolerance, double indefinite_tolerance, PivotedCholesky& out) {
  const Eigen::Index n = H.rows();
  Eigen::MatrixXd A = H;  // trailing block = the Schur complement still to factor, kept fully symmetric
  out.perm.resize(n);
  std::iota(out.perm.begin(), out.perm.end(), 0);
  out.R.setZero(n, n);
  out.rank = 0;
  out.remainder = 0.0;
  const double top = n > 0 ? std::max(H.diagonal().maxCoeff(), 1e-300) : 1.0;
  for (Eigen::Index k = 0; k < n; ++k) {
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
      A.row(k).swap(A.row(j));
      A.col(k).swap(A.col(j));
      out.R.col(k).swap(out.R.col(j));
      std::swap(out.perm[k], out.perm[j]);
    }
    const double r = std::sqrt(pivot);
    const Eigen::Index m = n - k - 1;
    out.R(k, k) = r;
    out.R.row(k).tail(m) = A.row(k).tail(m) / r;
    // Right-looking update of the trailing Schur complement: A22 -= r12^T r12.
    A.bottomRightCorner(m, m).noalias() -= out.R.row(k).tail(m).transpose() * out.R.row(k).tail(m);
    out.rank = static_cast<int>(k + 1);
  }
  out.R.conservativeResize(out.rank, n);
  return true;
}

}  // namespace slamlens::solve
