#include "slamlens/solve/envelope_cholesky.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>

namespace slamlens::solve {

namespace {

constexpr int kPanel = 48;  // block column width: big enough for the GEMM kernels, small against the band

// first[j] = first nonzero row of column c0 + j of the upper triangle (the profile), H holding the columns
// from c0 on.
std::vector<int> envelope(const Eigen::SparseMatrix<double>& H, int c0 = 0) {
  const int n = static_cast<int>(H.cols());
  std::vector<int> first(n);
  for (int j = 0; j < n; ++j) {
    const int begin = H.outerIndexPtr()[j], end = H.outerIndexPtr()[j + 1];
    first[j] = begin < end ? std::min(H.innerIndexPtr()[begin], c0 + j) : c0 + j;
  }
  return first;
}

// The panels: runs of at most kPanel consecutive columns whose profiles start within kSlack rows of the run's
// first row, as f(k0, k1, s) with s the run's first profile row. A tall column (a long track's landmark, kept in
// the reduced system after its observers) thus gets a narrow panel of its own instead of making its neighbours'
// panel tall; the short columns after it start a new one.
constexpr int kSlack = 48;

template <typename F>
void for_each_panel(const std::vector<int>& first, F&& f) {
  const int n = static_cast<int>(first.size());
  int k0 = 0, s = n > 0 ? first[0] : 0;
  for (int j = 1; j <= n; ++j) {
    if (j == n || j - k0 == kPanel || first[j] < s - kSlack || first[j] > s + kSlack) {
      f(k0, j, s);
      if (j < n) k0 = j, s = first[j];
    } else {
      s = std::min(s, first[j]);
    }
  }
}

// Multiply-adds of one panel of w columns with h rows above its diagonal block (forward substitution against
// the earlier panels, the rank update, the w x w Cholesky).
double panel_flops(double h, double w) { return h * h * w + h * w * w + w * w * w / 3.0; }

}  // namespace

double EnvelopeCholesky::flops(const Eigen::SparseMatrix<double>& H_upper) {
  double f = 0.0;
  for_each_panel(envelope(H_upper), [&](int k0, int k1, int s) { f += panel_flops(k0 - s, k1 - k0); });
  return f;
}

double EnvelopeCholesky::entries(const Eigen::SparseMatrix<double>& H_upper) {
  double e = 0.0;
  for_each_panel(envelope(H_upper), [&](int k0, int k1, int s) { e += double(k1 - s) * double(k1 - k0); });
  return e;
}

bool EnvelopeCholesky::compute(const Eigen::SparseMatrix<double>& H, double tolerance) {
  panels_.clear();
  values_.clear();
  return compute_tail(H, 0, tolerance);
}

int EnvelopeCholesky::refactor_start(int c) const {
  if (c >= n_ || panels_.empty()) return std::min(std::max(c, 0), n_);
  return panels_[panel_of_[std::max(c, 0)]].k0;
}

bool EnvelopeCholesky::compute_tail(const Eigen::SparseMatrix<double>& H, int c0, double tolerance) {
  const int n = static_cast<int>(H.rows());
  if (c0 < 0 || c0 > std::min(n, n_) || c0 + H.cols() != n) {
    throw std::logic_error("EnvelopeCholesky::compute_tail: the tail does not start at a factorized column");
  }
  if (unsolved_ > c0) {
    throw std::logic_error("EnvelopeCholesky::compute_tail: a stopped back substitution needs the panels from column " +
                           std::to_string(c0));
  }
  // The panels before c0 stay; the tail is partitioned anew (its profile may have changed).
  while (!panels_.empty() && panels_.back().k1 > c0) panels_.pop_back();
  if ((panels_.empty() ? 0 : panels_.back().k1) != c0) {
    throw std::logic_error("EnvelopeCholesky::compute_tail: column " + std::to_string(c0) + " starts no panel");
  }
  const std::size_t first_new = panels_.size();
  std::size_t size = panels_.empty() ? 0
                                     : panels_.back().offset + static_cast<std::size_t>(panels_.back().k1 - panels_.back().start) *
                                                                   static_cast<std::size_t>(panels_.back().k1 - panels_.back().k0);
  n_ = n;
  failed_.clear();
  panel_of_.resize(n_);
  const std::vector<int> first = envelope(H, c0);
  tail_flops_ = 0.0;
  for_each_panel(first, [&](int k0, int k1, int s) {
    k0 += c0, k1 += c0;
    tail_flops_ += panel_flops(k0 - s, k1 - k0);
    std::fill(panel_of_.begin() + k0, panel_of_.begin() + k1, static_cast<int>(panels_.size()));
    panels_.push_back({k0, k1, s, size});
    size += static_cast<std::size_t>(k1 - s) * static_cast<std::size_t>(k1 - k0);
  });
  values_.resize(size);
  if (first_new < panels_.size()) std::fill(values_.begin() + panels_[first_new].offset, values_.end(), 0.0);
  Eigen::VectorXd diagonal(n_ - c0);
  for (int j = c0; j < n_; ++j) {
    const Panel& p = panels_[panel_of_[j]];
    double* column = values_.data() + p.offset + static_cast<std::size_t>(j - p.k0) * (p.k1 - p.start);
    diagonal(j - c0) = 0.0;
    for (int q = H.outerIndexPtr()[j - c0]; q < H.outerIndexPtr()[j - c0 + 1]; ++q) {
      const int i = H.innerIndexPtr()[q];
      column[i - p.start] = H.valuePtr()[q];
      if (i == j) diagonal(j - c0) = H.valuePtr()[q];
    }
  }
  // Left-looking blocked Cholesky inside the profile. For the panel P = [k0, k1) whose profile starts at row s,
  // H_{0:s,P} = 0, so forward substitution keeps U_{0:s,P} = 0 and
  //     U_{[s,k0),P} = U_{[s,k0),[s,k0)}^{-T} H_{[s,k0),P},   U_PP = chol(H_PP - U_{[s,k0),P}^T U_{[s,k0),P}).
  // The forward substitution runs over the earlier panels Q that hold rows [s, k0), each contributing only the
  // rows of its own envelope (U_{i,Q} = 0 above Q's first row). A long track makes its own panel tall, not the
  // ones around it.
  for (std::size_t pi = first_new; pi < panels_.size(); ++pi) {
    const Panel& p = panels_[pi];
    Block A = panel(p);
    const int w = p.k1 - p.k0, h = p.k0 - p.start;
    for (std::size_t qi = static_cast<std::size_t>(panel_of_[p.start]); qi < pi; ++qi) {
      const Panel& q = panels_[qi];
      const Block Uq = panel(q);
      const int r0 = std::max(p.start, q.k0), r1 = q.k1;  // rows of P solved against Q's diagonal block
      const int lo = std::max(p.start, q.start);          // rows of x already known that Q's columns touch
      auto x = A.middleRows(r0 - p.start, r1 - r0);
      if (r0 > lo) {
        x.noalias() -= Uq.block(lo - q.start, r0 - q.k0, r0 - lo, r1 - r0).transpose() *
                       A.middleRows(lo - p.start, r0 - lo);
      }
      Uq.block(r0 - q.start, r0 - q.k0, r1 - r0, r1 - r0).triangularView<Eigen::Upper>().transpose().solveInPlace(x);
    }
    auto diagonal_block = A.bottomRows(w);
    if (h > 0) diagonal_block.selfadjointView<Eigen::Upper>().rankUpdate(A.topRows(h).transpose(), -1.0);
    Eigen::Ref<Eigen::MatrixXd> in_place = diagonal_block;
    const Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>, Eigen::Upper> llt(in_place);
    if (llt.info() != Eigen::Success) {
      for (int i = p.k0; i < n_; ++i) failed_.push_back(i);  // not positive definite from here on
      return false;
    }
    diagonal_block.triangularView<Eigen::StrictlyLower>().setZero();  // LLT on a Ref leaves it as it was
  }
  for (int i = c0; i < n_; ++i) {
    const Panel& p = panels_[panel_of_[i]];
    const double u = panel(p)(i - p.start, i - p.k0);
    const double pivot = u * u;
    if (!(std::isfinite(pivot) && pivot > tolerance * diagonal(i - c0))) failed_.push_back(i);
  }
  return failed_.empty();
}

template <typename Matrix>
void EnvelopeCholesky::forward_substitute(Matrix& x, std::size_t first_panel, int top) const {
  // Block row P of U^T y = b: U_PP^T y_P = b_P - U_{[s,k0),P}^T y_{[s,k0)}. x holds rows [top, n); the rows
  // above top are zero.
  for (std::size_t pi = first_panel; pi < panels_.size(); ++pi) {
    const Panel& p = panels_[pi];
    const ConstBlock A = panel(p);
    const int w = p.k1 - p.k0, lo = std::max(p.start, top);
    if (p.k0 > lo) {
      x.middleRows(p.k0 - top, w).noalias() -=
          A.middleRows(lo - p.start, p.k0 - lo).transpose() * x.middleRows(lo - top, p.k0 - lo);
    }
    A.bottomRows(w).triangularView<Eigen::Upper>().transpose().solveInPlace(x.middleRows(p.k0 - top, w));
  }
}

void EnvelopeCholesky::back_substitute(Eigen::Ref<Eigen::MatrixXd> x) const {
  // U x = y, block row P from the last: x_P = U_PP^{-1} y_P, after which the rows of P's envelope above it
  // lose U_{[s,k0),P} x_P.
  for (std::size_t pi = panels_.size(); pi-- > 0;) {
    const Panel& p = panels_[pi];
    const ConstBlock A = panel(p);
    const int w = p.k1 - p.k0, h = p.k0 - p.start;
    A.bottomRows(w).triangularView<Eigen::Upper>().solveInPlace(x.middleRows(p.k0, w));
    if (h > 0) x.middleRows(p.start, h).noalias() -= A.topRows(h) * x.middleRows(p.k0, w);
  }
}

Eigen::MatrixXd EnvelopeCholesky::solve(const Eigen::MatrixXd& b) const {
  Eigen::MatrixXd x = b;
  forward_substitute(x, 0, 0);
  back_substitute(x);
  return x;
}

int EnvelopeCholesky::solve_tail(const Eigen::VectorXd& b, int c0, double tolerance, Eigen::VectorXd& x,
                                  int stop_row) {
  forward_.conservativeResize(n_);
  forward_.tail(n_ - c0) = b.tail(n_ - c0);
  forward_substitute(forward_, c0 < n_ ? static_cast<std::size_t>(panel_of_[c0]) : panels_.size(), 0);
  const Eigen::Index old = x.size();
  x.conservativeResize(n_);
  if (n_ > old) x.tail(n_ - old).setZero();
  if (n_ == 0 || c0 >= n_) return n_;
  // U x = y changed only where the new columns reach: rows from s on, s the first row of the panel holding the
  // first row of any column >= c0. There the correction's right side is y - U x; above it, y - U x = 0 still,
  // but where a stopped back substitution left its right side (U's rows there are unchanged: they reach no
  // column >= c0).
  int s = c0;
  for (std::size_t pi = static_cast<std::size_t>(panel_of_[c0]); pi < panels_.size(); ++pi) s = std::min(s, panels_[pi].start);
  s = panels_[panel_of_[s]].k0;
  carry_.conservativeResize(n_);
  int pending = s;
  if (unsolved_ > 0) {
    if (unsolved_ < s) carry_.segment(unsolved_, s - unsolved_).setZero();  // substituted already
    pending = std::min(s, carried_from_);
  }
  carry_.segment(s, n_ - s) = forward_.segment(s, n_ - s);
  for (std::size_t pi = static_cast<std::size_t>(panel_of_[s]); pi < panels_.size(); ++pi) {
    const Panel& p = panels_[pi];
    const Block A = panel(p);
    const int lo = std::max(p.start, s);
    carry_.segment(lo, p.k1 - lo).noalias() -= A.middleRows(lo - p.start, p.k1 - lo) * x.segment(p.k0, p.k1 - p.k0);
  }
  return substitute_correction(x, panels_.size(), pending, c0, tolerance, stop_row);
}

int EnvelopeCholesky::finish_back_substitution(Eigen::VectorXd& x) {
  if (unsolved_ == 0) return n_;
  return substitute_correction(x, static_cast<std::size_t>(panel_of_[unsolved_ - 1]) + 1, carried_from_, stopped_c0_,
                               stopped_tolerance_, 0);
}

int EnvelopeCholesky::substitute_correction(Eigen::VectorXd& x, std::size_t end, int pending, int c0, double tolerance,
                                            int stop_row) {
  // From the last panel up while anything is carried (rows >= pending).
  int first_changed = n_;
  unsolved_ = 0;
  for (std::size_t pi = end; pi-- > 0;) {
    const Panel& p = panels_[pi];
    if (p.k1 <= pending) break;
    if (p.k1 <= stop_row) {
      unsolved_ = p.k1;
      carried_from_ = pending;
      stopped_c0_ = c0;
      stopped_tolerance_ = tolerance;
      break;
    }
    const Block A = panel(p);
    const int w = p.k1 - p.k0, h = p.k0 - p.start;
    auto d = carry_.segment(p.k0, w);
    A.bottomRows(w).triangularView<Eigen::Upper>().solveInPlace(d);
    if (p.k0 < c0 && !(d.cwiseAbs().maxCoeff() > tolerance)) continue;
    x.segment(p.k0, w) += d;
    first_changed = p.k0;
    if (h > 0) {
      const int top = panels_[panel_of_[p.start]].k0;
      if (top < pending) carry_.segment(top, pending - top).setZero(), pending = top;
      carry_.segment(p.start, h).noalias() -= A.topRows(h) * d;
    }
  }
  return first_changed;
}

Eigen::MatrixXd EnvelopeCholesky::inverse_block(const std::vector<int>& columns) const {
  const Eigen::Index k = static_cast<Eigen::Index>(columns.size());
  if (k == 0) return Eigen::MatrixXd(0, 0);
  const int first = *std::min_element(columns.begin(), columns.end());
  const std::size_t first_panel = static_cast<std::size_t>(panel_of_[first]);
  const int top = panels_[first_panel].k0;
  Eigen::MatrixXd Y = Eigen::MatrixXd::Zero(n_ - top, k);  // rows [top, n) of U^{-T} E
  for (Eigen::Index j = 0; j < k; ++j) Y(columns[j] - top, j) = 1.0;
  forward_substitute(Y, first_panel, top);
  const Eigen::MatrixXd Sigma = Y.transpose() * Y;
  return 0.5 * (Sigma + Sigma.transpose());
}

}  // namespace slamlens::solve
