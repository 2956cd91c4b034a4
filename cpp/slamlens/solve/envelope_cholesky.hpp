#pragma once
// Cholesky factorization H = U^T U inside H's envelope (profile): column j of the upper triangle is nonzero only
// from row f(j) to j, and the factor has no fill outside that envelope (George & Liu, "Computer Solution of Large
// Sparse Positive Definite Systems", ch. 4). A batch's reduced system, ordered by time, is block-banded (the band
// is the co-visibility of the states), so the envelope is the band and the factorization costs n b^2 -- done here
// by dense panels (Eigen's LLT, triangular-solve and GEMM kernels), left-looking so that a long track only widens
// its own panel, instead of scalar sparse elimination.
//
// Storage is the envelope only, panel by panel: the panel of columns [k0, k1) keeps rows [s, k1), s its first
// profile row, as one column-major block; panels are runs of columns whose profiles start at about the same row
// (a long track's tall landmark columns get a panel of their own). Memory, factorization and solves are then O(n (b + w)) and O(n b^2),
// never O(n^2): a 300 s batch (45,000 unknowns, band ~100) needs tens of MB, not an n x n buffer.
#include <cstddef>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

namespace slamlens::solve {

class EnvelopeCholesky {
 public:
  // Estimated multiply-adds of factorizing H_upper (compressed, upper triangle), panel by panel.
  static double flops(const Eigen::SparseMatrix<double>& H_upper);
  // Doubles the factor of H_upper occupies (its envelope, panel by panel).
  static double entries(const Eigen::SparseMatrix<double>& H_upper);
  // Factorizes; false if a pivot fails U_ii^2 > tolerance * H_ii (or H is not positive definite): then
  // failed_pivots() lists the unknowns.
  bool compute(const Eigen::SparseMatrix<double>& H_upper, double tolerance);
  const std::vector<int>& failed_pivots() const { return failed_; }
  // x = H^{-1} b (columns of b).
  Eigen::MatrixXd solve(const Eigen::MatrixXd& b) const;
  // The block of H^{-1} at the given rows/columns, E^T H^{-1} E = Y^T Y with Y = U^{-T} E (E: their unit
  // columns). Y is zero above the first row asked for, so the forward substitution starts there: the newest
  // state's covariance of a time-ordered batch costs the last few panels, not a solve over all n unknowns.
  Eigen::MatrixXd inverse_block(const std::vector<int>& columns) const;

 private:
  struct Panel {
    int k0, k1;          // its columns
    int start;           // first stored row (the first profile row of its columns)
    std::size_t offset;  // into values_: (k1 - start) x (k1 - k0), column-major
  };
  using Block = Eigen::Map<Eigen::MatrixXd>;
  using ConstBlock = Eigen::Map<const Eigen::MatrixXd>;
  Block panel(const Panel& p) { return Block(values_.data() + p.offset, p.k1 - p.start, p.k1 - p.k0); }
  ConstBlock panel(const Panel& p) const {
    return ConstBlock(values_.data() + p.offset, p.k1 - p.start, p.k1 - p.k0);
  }
  // U^T y = b in place; x holds the rows from panel `first_panel` on (the rows above it are zero).
  void forward_substitute(Eigen::MatrixXd& x, std::size_t first_panel) const;

  int n_ = 0;
  std::vector<Panel> panels_;
  std::vector<int> panel_of_;  // column -> its panel
  std::vector<double> values_;
  std::vector<int> failed_;
};

}  // namespace slamlens::solve
