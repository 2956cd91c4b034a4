#include "slamlens/solve/envelope_cholesky.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>

namespace slamlens::solve {

namespace {

constexpr int kPanel = 48;  // block column width: big enough for the GEMM kernels, small against the band

// first[j] = first nonzero row of column j of the upper triangle; then min over columns >= j, so that the rows a
// panel of columns [k0, k1) reaches are one contiguous range [first[k0], k1).
std::vector<int> envelope(const Eigen::SparseMatrix<double>& H) {
  const int n = static_cast<int>(H.cols());
  std::vector<int> first(n);
  for (int j = 0; j < n; ++j) {
    const int begin = H.outerIndexPtr()[j], end = H.outerIndexPtr()[j + 1];
    first[j] = begin < end ? std::min(H.innerIndexPtr()[begin], j) : j;
  }
  for (int j = n - 2; j >= 0; --j) first[j] = std::min(first[j], first[j + 1]);
  return first;
}

}  // namespace

double EnvelopeCholesky::flops(const Eigen::SparseMatrix<double>& H_upper) {
  const std::vector<int> first = envelope(H_upper);
  double f = 0.0;
  for (std::size_t j = 0; j < first.size(); ++j) {
    const double h = static_cast<double>(j - first[j] + 1);
    f += 0.5 * h * h;
  }
  return f;
}

bool EnvelopeCholesky::compute(const Eigen::SparseMatrix<double>& H, double tolerance) {
  const int n = static_cast<int>(H.cols());
  first_ = envelope(H);
  failed_.clear();
  U_.setZero(n, n);
  for (int j = 0; j < n; ++j) {
    for (int p = H.outerIndexPtr()[j]; p < H.outerIndexPtr()[j + 1]; ++p) U_(H.innerIndexPtr()[p], j) = H.valuePtr()[p];
  }
  const Eigen::VectorXd diagonal = U_.diagonal();
  // Right-looking blocked Cholesky restricted to the envelope. For the panel [k0, k1): U_kk = chol(A_kk),
  // U_k,r = U_kk^{-T} A_k,r over the columns r = [k1, J) the panel reaches (first[J] >= k1 beyond), then
  // A_rr -= U_k,r^T U_k,r.
  for (int k0 = 0; k0 < n; k0 += kPanel) {
    const int k1 = std::min(n, k0 + kPanel), w = k1 - k0;
    Eigen::Ref<Eigen::MatrixXd> diagonal_block = U_.block(k0, k0, w, w);
    const Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>, Eigen::Upper> llt(diagonal_block);  // in place
    if (llt.info() != Eigen::Success) {
      for (int i = k0; i < n; ++i) failed_.push_back(i);  // not positive definite from here on
      return false;
    }
    int J = k1;
    while (J < n && first_[J] < k1) ++J;
    const int m = J - k1;
    if (m == 0) continue;
    auto panel = U_.block(k0, k1, w, m);
    U_.block(k0, k0, w, w).triangularView<Eigen::Upper>().transpose().solveInPlace(panel);
    U_.block(k1, k1, m, m).selfadjointView<Eigen::Upper>().rankUpdate(panel.transpose(), -1.0);
  }
  U_.triangularView<Eigen::StrictlyLower>().setZero();  // LLT on a Ref leaves the other triangle as it was
  for (int i = 0; i < n; ++i) {
    const double pivot = U_(i, i) * U_(i, i);
    if (!(std::isfinite(pivot) && pivot > tolerance * diagonal(i))) failed_.push_back(i);
  }
  return failed_.empty();
}

Eigen::MatrixXd EnvelopeCholesky::solve(const Eigen::MatrixXd& b) const {
  Eigen::MatrixXd x = U_.triangularView<Eigen::Upper>().transpose().solve(b);
  U_.triangularView<Eigen::Upper>().solveInPlace(x);
  return x;
}

}  // namespace slamlens::solve
