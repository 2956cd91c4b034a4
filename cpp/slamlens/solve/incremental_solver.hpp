#pragma once
// Incremental Gauss-Newton for a problem that grows at its end (the batch preset: nothing is marginalized, one
// step per frame), after the ideas of iSAM and iSAM2 (Kaess et al., "iSAM: Incremental Smoothing and Mapping",
// T-RO 2008; "iSAM2: Incremental Smoothing and Mapping Using the Bayes Tree", IJRR 2012) on the envelope
// Cholesky of envelope_cholesky.hpp instead of a Bayes tree:
//   - The linear system is kept between steps, about a linearization point theta: each residual's whitened
//     Jacobians J are cached, taken at the estimate x = theta [+] delta when it was (re)linearized, with its
//     residual moved to theta to first order, r(x) - J delta; H = sum J^T J and g = sum J^T r (landmarks
//     Schur-eliminated, 3x3 each) are updated only by the residuals that are new, removed, changed (mark_changed)
//     or relinearized, and the step solves H d = -g for the whole offset d = x [-] theta; the estimate is
//     x = theta [+] d.
//   - Relinearization by threshold (iSAM2's "fluid relinearization"): a variable whose offset |d|_inf exceeds
//     relinearize_threshold gets theta = x, and every residual touching it is linearized again at the estimate.
//     A landmark whose Schur complement is rebuilt (a view added or removed, an observer relinearized) is
//     relinearized with all its views, so that its residuals share one linearization point.
//   - Incremental factorization: reduced variables keep the order in which they appeared (frame after frame),
//     so a new frame changes H only in the columns of its own variables and of the variables its residuals and
//     their landmarks' other observers touch. From the first changed column c on the factor is recomputed
//     (EnvelopeCholesky::compute_tail); the panels before c's stay, and so do the forward substitution's rows.
//     The back substitution runs over the whole factor (O(its entries), no relinearization).
//   - A frame's two steps (the re-solve after the chi-square gate): the first writes only what it changed (its
//     tail), stopping its back substitution there; the re-solve carries the rest with its own correction, or
//     finish() completes it, so the work over the whole run is done once per frame (IncrementalOptions).
// A threshold far below any offset relinearizes every residual at every step: each step is then the Gauss-Newton
// step of Solver::gauss_newton_step at the current values (the same system, summed in another order).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <tuple>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "slamlens/cost/problem.hpp"
#include "slamlens/cost/residual_linearizer.hpp"
#include "slamlens/lie/types.hpp"
#include "slamlens/solve/envelope_cholesky.hpp"
#include "slamlens/solve/incremental_stats.hpp"

namespace slamlens::solve {

struct IncrementalOptions {
  double relinearize_threshold = 0.1;  // iSAM2's: relinearize a variable when |x [-] theta|_inf exceeds this
  // A variable's estimate is rewritten when its offset moved by more than this fraction of the threshold since it
  // was last written, and the back substitution leaves out such corrections before the changed columns (iSAM2's
  // wildfire threshold, there 1e-3 absolute at 0.1); the offset stays that of the value written, so x = theta
  // [+] d holds throughout. 0: the exact solution of the kept system. The preset keeps 0: on the 300 s torus
  // 1e-3 left the final solve a worse start (ATE 0.365 against 0.307 m) and saved no time (docs/batch.md).
  double estimate_tolerance = 0.0;
  double rank_tolerance = 1e-12;       // pivot test of checked_cholesky.hpp
  // The steps of one frame: its first, and after the chi-square gate removed views the re-solve (resolve =
  // true). A frame's tail is what its first step changed: the states of the refactorized columns and the rebuilt
  // landmarks (the newest frame's, whose views the gate tests). The re-solve relinearizes by threshold only within
  // that tail; an offset elsewhere is relinearized at the next frame's first step.
  bool resolve = false;
  // A first step writes only the tail's estimates (all the gate reads, and with the estimates the re-solve
  // linearizes at, written on demand, all it reads) and keeps the others in its solution until the re-solve or
  // finish() writes them: the same values (to round-off: the back substitution above the tail is summed with the
  // re-solve's), but the work over the whole run done once per frame instead of once per step. false: every step
  // back-substitutes and writes every estimate.
  bool defer_estimates = false;
};

class IncrementalSolver {
 public:
  // One Gauss-Newton step on the kept system (updated for what changed since the last step); sets every free
  // variable to theta [+] d. Throws RankDeficientError naming undetermined variables (a landmark whose views
  // are degenerate, as Solver does); the next step then starts afresh from the current values.
  IncrementalStepStats step(cost::Problem& problem, const IncrementalOptions& options);
  // A residual whose block changed its values without a change of structure (an IMU interval re-preintegrated):
  // linearized again by the next step.
  void mark_changed(cost::ResidualId id) { changed_.push_back(id); }
  // Writes the estimates a first step with defer_estimates kept back (no-op when none are): called once the
  // frame's steps are done, before anything reads the whole run's values. A step does it itself when it needs to.
  void finish(cost::Problem& problem);
  // Forget the kept system: the next step linearizes everything at the current values.
  void reset();
  // Whether the last step's factor is that of `problem` as it is now (no residual or variable added or removed
  // since): covariance() is then that of the step's system.
  bool factor_current(const cost::Problem& problem) const {
    return valid_ && problem.instance_id() == problem_id_ && problem.structure_version() == version_;
  }
  // The block of H^{-1} of the last step's system at reduced variables `ids` (not landmarks), in their order.
  Eigen::MatrixXd covariance(const std::vector<cost::VariableId>& ids) const;

 private:
  struct VariableState {
    int reduced = -1;  // block column of the reduced system, or -1 for an eliminated landmark
    int dim = 0;       // tangent
    cost::VariableKind kind;
    manifold::ChartKind chart;
    std::array<double, cost::kMaxStorageDim> theta{};
    std::array<double, cost::kMaxTangentDim> delta{};  // x [-] theta after the last step (the value is x)
    bool listed = false;  // in over_threshold_
    double max_offset() const {
      double moved = 0.0;
      for (int i = 0; i < dim; ++i) moved = std::max(moved, std::abs(delta[i]));
      return moved;
    }
    // theta = x (the value apply() wrote), offset 0.
    void relinearize();
  };
  struct CachedResidual {
    std::vector<cost::VariableId> vars;  // the residual's (kept: its terms are taken out after it is removed)
    int rows = 0;                  // 0: could not be evaluated at theta (adds nothing)
    std::vector<double> J, r;      // rows x (sum of tangent dims), column-major; rows
    std::vector<int> column;       // per variable of the residual: its first column in J
    cost::VariableId landmark = -1;  // the eliminated landmark it touches, or -1
    bool in_system = false;
  };
  struct Coupling {
    int reduced;
    Eigen::Matrix<double, cost::kMaxTangentDim, 3> W;  // H_{reduced, landmark}, top dim rows
  };
  struct Landmark {
    VariableState* state = nullptr;  // its entry of variables_
    std::vector<cost::ResidualId> residuals;
    bool in_system = false;  // its Schur complement is in H, g (with the values below)
    Mat3 H_inv = Mat3::Zero();
    Vec3 b = Vec3::Zero();
    std::vector<Coupling> couplings;
    int reach = 0;  // end of the last scalar column it couples to
  };
  struct Entry {
    int row;             // block row
    std::size_t offset;  // into pool_, d_row x d_col column-major
  };
  struct Column {
    cost::VariableId id;
    int offset, dim;
    std::vector<Entry> entries;  // by row
    VariableState* state = nullptr;  // its entry of variables_
  };

  void start(cost::Problem& problem);
  VariableState& register_variable(const cost::Problem& problem, cost::VariableId id);
  double* block(int row, int col);
  void touch(int reduced) { first_changed_ = std::min(first_changed_, columns_[reduced].offset); }
  // sign = +1 / -1: adds / removes a residual's J^T J, J^T r over reduced variables (not its landmark part).
  void add_reduced_terms(const CachedResidual& c, double sign);
  // Adds (sign +1, from the cached residuals; throws for a singular landmark block) or removes (-1, the
  // values added before) a landmark's residuals' terms and its Schur complement.
  void add_landmark(cost::VariableId id, Landmark& l, double sign);
  // Takes a landmark's residuals' reduced terms out of H, g (those in the system).
  void remove_residual_terms(const Landmark& l);
  // sign -1: subtracts a landmark's Schur complement (its H_inv, b, couplings) from H, g; +1 adds it back.
  void add_schur_complement(const Landmark& l, double sign);
  // The block column holding scalar column c (-1 before the first).
  int block_of_column(int c) const;
  void linearize(cost::Problem& problem, cost::ResidualId id);
  void assemble_tail(int c0);
  // Relinearizes the variables whose offset passed the threshold when they were written (a re-solve: only those
  // of the frame's tail) and queues their residuals in todo_.
  void relinearize_over_threshold(const cost::Problem& problem, const IncrementalOptions& options,
                                  IncrementalStepStats& stats);
  // Whether a variable is in the frame's tail: a state of a column from the first step's first refactorized one
  // on, or a landmark that step rebuilt.
  bool in_tail(cost::VariableId id, const VariableState& s) const;
  // Whether a variable's estimate is one a deferring first step kept back (not written since).
  bool deferred(cost::VariableId id, const VariableState& s) const;
  // Completes the back substitution a deferring first step stopped (the kept-back estimates start earlier then).
  void complete_back_substitution();
  // Writes the kept-back estimates of the variables the re-solve is about to linearize at (todo_'s residuals and
  // the rebuilt landmarks with their views), from the first step's solution.
  void write_deferred_inputs(cost::Problem& problem);
  // Writes the estimates of the last solve: states from column first_solved on (tail_only: and from the frame's
  // tail on) and the landmarks coupled to them (tail_only: the rebuilt ones).
  void apply(cost::Problem& problem, int first_solved, double tolerance, bool tail_only);
  // Stages x = theta [+] delta for set_values (when delta moved by more than tolerance since it was written).
  void stage(cost::VariableId id, VariableState& s, const double* delta, double tolerance);
  void stage_state(const Column& col, double tolerance);
  void stage_landmark(cost::VariableId id, Landmark& l, double tolerance);
  void commit_staged(cost::Problem& problem);

  bool valid_ = false;
  double rank_tolerance_ = 1e-12;
  std::uint64_t problem_id_ = 0, version_ = 0;
  cost::ResidualId next_new_ = 0;  // residual ids below this one have been seen
  std::unordered_map<cost::VariableId, VariableState> variables_;
  std::unordered_map<cost::ResidualId, CachedResidual> cache_;
  std::map<cost::VariableId, Landmark> landmarks_;  // by id: apply() writes the estimates in the problem's order
  std::vector<Column> columns_;
  std::vector<double> pool_;
  int n_ = 0;
  Eigen::VectorXd g_, x_;
  int first_changed_ = 0;  // first scalar column of H changed since the last factorization
  EnvelopeCholesky factor_;
  Eigen::SparseMatrix<double> tail_;
  cost::ResidualLinearizer linearizer_;
  // The frame's tail and what its first step kept back.
  std::vector<cost::VariableId> rebuilt_;         // landmarks rebuilt since the last apply()
  std::vector<cost::VariableId> tail_landmarks_;  // those the frame's first step rebuilt, sorted
  int tail_column_ = 0;                           // the frame's first step's first refactorized column
  bool deferred_ = false;   // that step kept back the estimates outside its tail (finish() writes them)
  int deferred_from_ = 0;   // the first column solved for them
  double threshold_ = 0.0;  // the relinearization threshold of the last step
  std::vector<cost::VariableId> over_threshold_;  // written with an offset above the threshold
  // Scratch, kept between steps.
  std::vector<cost::ResidualId> changed_, removed_, todo_;
  std::vector<cost::VariableId> dirty_landmarks_, undetermined_;
  std::vector<cost::VariableId> inputs_;  // write_deferred_inputs: the variables the re-solve linearizes at
  std::vector<cost::VariableId> written_ids_;
  std::vector<double> written_values_;
  std::vector<std::tuple<cost::VariableId, std::size_t, int>> sorted_;  // (id, offset into written_values_, size)
  std::vector<double> sorted_values_;
  std::vector<Coupling> couplings_;
};

}  // namespace slamlens::solve
