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

  // Refactorization of a changed tail (solve/incremental_solver.hpp). Left-looking, a panel depends only on H's
  // columns up to its own and on the panels before it: after a change of H in columns >= c only, the panels
  // before c's panel stay as they are. refactor_start(c) is the first column of that panel (n with c >= n).
  int refactor_start(int c) const;
  // Multiply-adds of the last compute_tail (of compute: the whole factorization).
  double tail_flops() const { return tail_flops_; }
  // Keeps the panels before column c0 (from refactor_start, or 0) and factorizes columns [c0, n) of H, given as
  // H_tail: n rows, columns [c0, n) of H's upper triangle. The same factor as compute() on the whole H when H's
  // columns before c0 are those factorized before; false as compute() (failed_pivots: columns >= c0).
  bool compute_tail(const Eigen::SparseMatrix<double>& H_tail, int c0, double tolerance);
  // x = H^{-1} b after compute_tail(.., c0, ..), for a b whose rows before c0 are those of the previous
  // solve_tail: the forward substitution U^T y = b keeps its rows before c0 and runs from c0's panel. x holds the
  // previous solution (shorter: the new rows start at 0); it is corrected by U^{-1} (y - U x), whose right side
  // vanishes above the rows the changed columns reach. The correction's back substitution runs upwards until
  // nothing is left to carry, and leaves a panel before c0 as it was where its correction is at most
  // `tolerance` (iSAM2's wildfire threshold; 0: none left out, the exact solution). Returns the first row changed.
  // With stop_row > 0 the back substitution stops above the panel holding stop_row: rows before that panel keep
  // their old values and their part of the correction waits (back_substitution_pending) until the next solve_tail
  // carries it with its own, or finish_back_substitution completes it; compute_tail may then refactorize only
  // columns from the first such row on.
  int solve_tail(const Eigen::VectorXd& b, int c0, double tolerance, Eigen::VectorXd& x, int stop_row = 0);
  bool back_substitution_pending() const { return unsolved_ > 0; }
  int unsolved_rows() const { return unsolved_; }  // rows [0, unsolved_rows()) wait for their correction
  // Completes the stopped back substitution of the x solve_tail corrected; returns the first row changed (n if
  // none).
  int finish_back_substitution(Eigen::VectorXd& x);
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
  // U^T y = b in place from panel `first_panel` on; x holds rows [top, n) (top <= that panel's first column),
  // the rows above top are zero and those in [top, first panel) already solved.
  template <typename Matrix>
  void forward_substitute(Matrix& x, std::size_t first_panel, int top) const;
  void back_substitute(Eigen::Ref<Eigen::MatrixXd> x) const;  // U x = y in place (all n rows)
  // The correction's back substitution over panels before `end`, upwards while rows >= pending carry anything;
  // carry_ holds the right side. Stops above stop_row (see solve_tail). Returns the first row changed.
  int substitute_correction(Eigen::VectorXd& x, std::size_t end, int pending, int c0, double tolerance, int stop_row);

  int n_ = 0;
  double tail_flops_ = 0.0;
  std::vector<Panel> panels_;
  std::vector<int> panel_of_;  // column -> its panel
  std::vector<double> values_;
  std::vector<int> failed_;
  Eigen::VectorXd forward_;  // solve_tail: U^{-T} b of the last call
  Eigen::VectorXd carry_;    // solve_tail: the correction's right side, rows from the lowest still carried
  int unsolved_ = 0;         // a stopped back substitution: rows [0, unsolved_) not corrected yet,
  int carried_from_ = 0;     // their right side in carry_ from this row on (zero above it)
  int stopped_c0_ = 0;       // and the c0 and tolerance of the solve_tail that stopped
  double stopped_tolerance_ = 0.0;
};

}  // namespace slamlens::solve
