#include "slamlens/solve/envelope_cholesky.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>

namespace slamlens::solve {

namespace {

constexpr int kPanel = 48;  // block column width: big enough for the GEMM kernels, small against the band

// first[j] = first nonzero row of column j of the upper triangle (the profile).
std::vector<int> envelope(const Eigen::SparseMatrix<double>& H) {
  const int n = static_cast<int>(H.cols());
  std::vector<int> first(n);
  for (int j = 0; j < n; ++j) {
    const int begin = H.outerIndexPtr()[j], end = H.outerIndexPtr()[j + 1];
    first[j] = begin < end ? std::min(H.innerIndexPtr()[begin], j) : j;
  }
  return first;
}

// The first profile row of the panel [k0, k1).
int panel_start(const std::vector<int>& first, int k0, int k1) {
  return *std::min_element(first.begin() + k0, first.begin() + k1);
}

}  // namespace

double EnvelopeCholesky::flops(const Eigen::SparseMatrix<double>& H_upper) {
  const std::vector<int> first = envelope(H_upper);
  const int n = static_cast<int>(first.size());
  double f = 0.0;
  for (int k0 = 0; k0 < n; k0 += kPanel) {
    const int k1 = std::min(n, k0 + kPanel);
    const double h = k0 - panel_start(first, k0, k1), w = k1 - k0;
    f += h * h * w + h * w * w + w * w * w / 3.0;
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
  // Left-looking blocked Cholesky inside the profile. For the panel P = [k0, k1) whose profile starts at row s,
  // H_{0:s,P} = 0, so forward substitution keeps U_{0:s,P} = 0 and
  //     U_{[s,k0),P} = U_{[s,k0),[s,k0)}^{-T} H_{[s,k0),P},   U_PP = chol(H_PP - U_{[s,k0),P}^T U_{[s,k0),P}).
  // A long track makes its own panel tall, not the ones around it.
  for (int k0 = 0; k0 < n; k0 += kPanel) {
    const int k1 = std::min(n, k0 + kPanel), w = k1 - k0;
    const int s = panel_start(first_, k0, k1), h = k0 - s;
    if (h > 0) {
      auto above = U_.block(s, k0, h, w);
      U_.block(s, s, h, h).triangularView<Eigen::Upper>().transpose().solveInPlace(above);
      U_.block(k0, k0, w, w).selfadjointView<Eigen::Upper>().rankUpdate(above.transpose(), -1.0);
    }
    Eigen::Ref<Eigen::MatrixXd> diagonal_block = U_.block(k0, k0, w, w);
    const Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>, Eigen::Upper> llt(diagonal_block);  // in place
    if (llt.info() != Eigen::Success) {
      for (int i = k0; i < n; ++i) failed_.push_back(i);  // not positive definite from here on
      return false;
    }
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
