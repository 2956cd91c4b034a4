#pragma once
// Block-sparse Gauss-Newton normal equations H d = -b, H = sum J_i^T J_i, b = sum J_i^T r_i (P1 Alg. 3),
// in the layout of an Ordering: a reduced system (dense, or sparse above `dense_limit` unknowns) plus 3x3
// landmark blocks and their couplings, which schur_eliminate_landmarks() folds into the reduced system:
//     H_rr <- H_rr - sum_l H_rl H_ll^{-1} H_lr,   b_r <- b_r - sum_l H_rl H_ll^{-1} b_l.
// Buffers are kept between calls; accumulation allocates nothing per residual.
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "slamlens/cost/linear_prior.hpp"
#include "slamlens/cost/residual_linearizer.hpp"
#include "slamlens/lie/types.hpp"
#include "slamlens/solve/block_sparse_matrix.hpp"
#include "slamlens/solve/envelope_cholesky.hpp"
#include "slamlens/solve/ordering.hpp"

namespace slamlens::solve {

class NormalEquations {
 public:
  // Sizes and zeroes every block for this ordering (its residuals define the landmark couplings).
  void reset(const cost::Problem& problem, const Ordering& ordering, bool dense);
  // Adds one linearized residual (ordering must be the one given to reset()).
  void add(const cost::Residual& residual, const cost::ResidualLinearizer& lin, const Ordering& ordering);
  // Adds a linear prior's terms from its cached information, without forming its Jacobian (see
  // prior_normal_equations.cpp); the same sums as linearizing it and calling add(). Returns its rho(||r||^2), or
  // NaN when no cost is wanted and the prior's square root is deferred (it then stays so).
  double add_prior(const cost::Problem& problem, const cost::Residual& residual,
                   const cost::LinearPriorResidual& prior, const Ordering& ordering, bool want_cost = true);
  // Linearizes every residual of the ordering at the current values and adds it (linear priors through
  // add_prior); returns the cost sum rho(||r||^2) there (NaN without want_cost if a deferred prior is among them)
  // and the ids of the residuals that could be evaluated. With `robust_norms`, also each ordering residual's
  // ||r||^2 where it has a robust loss and could be evaluated (NaN elsewhere), in the ordering's order.
  double accumulate(const cost::Problem& problem, const Ordering& ordering, cost::ResidualLinearizer& lin,
                    std::vector<cost::ResidualId>* active = nullptr, bool want_cost = true,
                    std::vector<double>* robust_norms = nullptr);
  // Levenberg-Marquardt: H_ii += lambda * max(H_ii, min_diagonal) on every diagonal entry.
  void add_damping(double lambda, double min_diagonal = 1e-6);
  // Adds lambda to the diagonal of the given variables' blocks (explicit regularization).
  void add_identity(const Ordering& ordering, const std::vector<cost::VariableId>& ids, double lambda);

  // Folds the landmarks into the reduced system; throws RankDeficientError naming an undetermined landmark.
  void schur_eliminate_landmarks(const Ordering& ordering, double rank_tolerance);
  // Factorizes the reduced system (after elimination): dense Cholesky; in sparse mode the envelope Cholesky when
  // the envelope is narrow (<= kEnvelopeMaxEntries stored, <= kEnvelopeMaxFlops), else sparse LDLT reusing the
  // symbolic analysis while the pattern is unchanged. Throws RankDeficientError with `context`.
  void factorize(const Ordering& ordering, double rank_tolerance, const std::string& context);
  // Solves the reduced system (after elimination) for d_r = -H_rr^{-1} b_r and back-substitutes the landmarks;
  // delta is laid out as [reduced..., landmark 0 (3), landmark 1 (3), ...]. Leaves the factorization in place.
  void solve(const Ordering& ordering, double rank_tolerance, Eigen::VectorXd& delta);
  // After solve(): the cost decrease the linearized (and damped) model predicts for `delta`, -b^T d + d^T Lambda d
  // (Lambda: the damping added), with b the gradient before the landmark elimination.
  double model_decrease(const Eigen::VectorXd& delta) const;
  // After factorize()/solve(): the block of H_rr^{-1} at the given scalar rows/columns of the reduced system
  // (symmetrized), by solving for those unit columns only (the envelope: forward substitution from the first
  // of them, EnvelopeCholesky::inverse_block).
  Eigen::MatrixXd reduced_inverse_block(const std::vector<int>& columns) const;

  static constexpr double kEnvelopeMaxEntries = 6.7e7;  // its factor's envelope: 512 MB
  static constexpr double kEnvelopeMaxFlops = 2e10;

  bool dense() const { return dense_; }
  // The reduced H (upper triangle valid; dense mode) and b.
  const Eigen::MatrixXd& reduced_H() const { return H_; }
  Eigen::MatrixXd reduced_H_full() const;
  const Eigen::VectorXd& reduced_b() const { return b_; }
  // Sparse mode: the reduced H (upper triangle), assembled from the accumulated blocks.
  const Eigen::SparseMatrix<double>& reduced_H_sparse();

 private:
  // The column ranges of a Jacobian block that can be nonzero: all, or the first and last three of a 9-column
  // block whose middle three are exactly zero.
  struct ColumnSpans {
    int start[2];
    int width[2];
    int count;
  };
  static ColumnSpans nonzero_columns(const double* J, int rows, int columns);
  struct Coupling {
    int reduced_index;
    int pool_offset;  // d_i x 3 block H_il, column-major
  };
  double* coupling(int landmark, int reduced_index);
  void declare_sparse_pattern(const cost::Problem& problem, const Ordering& o);

  void add_reduced_block(int i, int j, const Eigen::Ref<const Eigen::MatrixXd>& block, const Ordering& o);

  bool dense_ = true;
  int n_ = 0;
  int n_blocks_ = 0;  // reduced variables
  Eigen::MatrixXd H_;
  Eigen::VectorXd b_;
  Eigen::VectorXd b_before_schur_;  // the reduced gradient as accumulated (schur_eliminate_landmarks changes b_)
  Eigen::VectorXd damping_;         // add_damping: the amount added to each diagonal entry, in delta's layout
  BlockSparseMatrix blocks_;  // sparse mode: the reduced H's upper block triangle
  Eigen::SparseMatrix<double> H_sparse_;
  // The sparse factorization and the pattern it was analyzed for: windows of the same structure reuse the
  // fill-reducing ordering and only refactorize.
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Upper> ldlt_;
  Eigen::LLT<Eigen::MatrixXd, Eigen::Upper> llt_;
  // Sparse mode, when the reduced system's envelope is narrow enough (block-banded, as a batch ordered by time):
  // the dense-block envelope Cholesky instead of the scalar sparse LDLT.
  EnvelopeCholesky envelope_;
  bool use_envelope_ = false;
  std::vector<int> analyzed_outer_, analyzed_inner_;
  bool same_pattern_as_analyzed();
  std::vector<Mat3> H_ll_, H_ll_inv_;
  std::vector<Vec3> b_l_;
  std::vector<std::vector<Coupling>> couplings_;
  std::vector<double> pool_;
  std::vector<int> block_of_;  // scratch: residual variable k -> slot
  std::vector<ColumnSpans> spans_;  // scratch: residual variable k -> its Jacobian block's nonzero columns
  // add_prior scratch, grown to the largest prior and reused.
  std::vector<const double*> prior_values_;
  std::vector<manifold::ChartKind> prior_charts_;
  std::vector<char> prior_has_D_;
  std::vector<double> prior_D_;  // 81 per variable
  Eigen::VectorXd prior_delta_, prior_r_, prior_g_;
};

}  // namespace slamlens::solve
