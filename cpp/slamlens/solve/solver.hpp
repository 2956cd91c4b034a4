#pragma once
// The two moves of P1 on a cost::Problem, with buffers reused between calls:
//   gauss_newton_step       P1 Alg. 3 / Thm 4.1 (on manifolds, App. B4 eq. 14): linearize at x*, solve
//                           (J^T J) d = -J^T C, x <- x* [+] d; J^T J at x* is the information.
//   levenberg_marquardt_step  the same with H + lambda diag(H), accepted only if the cost decreases.
//   solve                   steps until converged (criteria below).
//   marginalize             P1 Alg. 4 / Thm 4.2: linearize the residuals touching x_M, eliminate x_M, replace
//                           them by one LinearPriorResidual on the Markov blanket x_K.
//   covariance              joint covariance of chosen variables, (J^T J)^{-1} blocks at the current values.
// Landmarks (Point3, InverseDepth) are Schur-eliminated first; the reduced system is solved by dense Cholesky up
// to `dense_limit` unknowns and above by the envelope (band) Cholesky when the system is block-banded, else by
// sparse LDLT (Eigen SimplicialLDLT); see NormalEquations::factorize. Above `dense_limit` the landmarks whose
// elimination would widen that band most stay in the reduced system, each after its last observer (ordering.hpp
// long_span_landmarks). Linear priors enter the normal equations
// from their cached information R^T R (NormalEquations::add_prior).
#include <string>
#include <vector>

#include <Eigen/Core>

#include "slamlens/cost/problem.hpp"
#include "slamlens/cost/residual_linearizer.hpp"
#include "slamlens/solve/normal_equations.hpp"
#include "slamlens/solve/ordering.hpp"

namespace slamlens::solve {

struct SolverOptions {
  bool schur_landmarks = true;
  int dense_limit = 1000;         // reduced unknowns above which the sparse factorization is used
  double rank_tolerance = 1e-12;  // pivot test of checked_cholesky.hpp
};

struct StepOptions {
  // Return the information J^T J at x* over all free variables (landmarks not eliminated), in `ids` order.
  bool want_information = false;
  // P1 Alg. 1 / Thm 4.1, eq. (15): after the step the linearized residuals are replaced by one linear prior
  // ||R (x [-] mu)||^2 with R^T R = J^T J and mu the new estimate (what an EKF update keeps).
  bool replace_with_prior = false;
  // Evaluate the cost before and after the step (StepResult.cost_before / cost_after; NaN when false). Without it a
  // deferred prior's square root is never needed (MarginalizationOptions::defer_square_root). Levenberg-Marquardt
  // always evaluates it (its acceptance test).
  bool evaluate_cost = true;
};

struct StepResult {
  double cost_before = 0.0;  // at x*
  double cost_after = 0.0;   // of the same residuals at the new estimate (the accepted one for LM); see StepOptions
  double step_norm = 0.0;    // ||d||
  double predicted_decrease = 0.0;  // what the linearized (damped) model predicted: -b^T d + d^T Lambda d
  // Robust residuals (with cost_after; 0 without robust losses). The model is the IRLS one, weights w0 =
  // rho'(s0) frozen at x*: `robust_gap` = sum rho(s0) - rho(s1) - w0 (s0 - s1), the part of the actual decrease
  // that is the loss's curvature, not the residuals' (s = ||r||^2 before / after the step). `reweighting_gain`
  // = sum (w1 - w0)^2 s1 / w1 bounds what the next step's model would gain from the new weights w1 = rho'(s1)
  // alone: where the frozen-weight model was exact, x1 minimizes it, the next gradient is sum (w1 - w0) J^T r1,
  // and g^T H^-1 g <= sum ||e||^2 for g = sum A_i^T e_i with H >= sum A_i^T A_i (A_i = sqrt(w1) J_i).
  double robust_gap = 0.0;
  double reweighting_gain = 0.0;
  bool accepted = true;      // LM only: false if the step was rejected and the values restored
  double lambda = 0.0;       // LM: the damping used
  std::vector<cost::VariableId> ids;  // the solved variables, in the order of `information`
  std::vector<int> offsets;
  Eigen::MatrixXd information;         // empty unless want_information
  cost::ResidualId prior = -1;         // the linear prior added by replace_with_prior
};

struct ConvergenceCriteria {
  int max_iterations = 50;
  double step_tolerance = 1e-10;            // stop when ||d|| <= step_tolerance
  double relative_cost_tolerance = 1e-12;   // or when (c_before - c_after) <= tol * c_before
  // Or (when > 0) after an accepted step whose decrease the linearized model predicted to within this fraction of
  // the cost: the cost is then nearly quadratic where the step went, and another linearization would gain about
  // that mismatch (exact for a linear least-squares problem after one step). With robust losses the model is the
  // IRLS one (weights frozen at x*: StepResult::robust_gap), and what the next linearization could gain is that
  // mismatch plus the new weights' bound StepResult::reweighting_gain. 0: off.
  double model_tolerance = 0.0;
  bool levenberg_marquardt = false;
};

struct SolveSummary {
  int iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  bool converged = false;
  std::string reason;  // "step", "cost", "model", "max_iterations", "cost_increased", "lambda_overflow", "empty"
};

struct MarginalizationOptions {
  // Keep the blanket's Jacobians at their current values from now on (sets their first estimates) and store
  // the linear prior about the first estimate where one exists.
  bool first_estimate_jacobians = false;
  // Explicit Tikhonov term added to the diagonal of the marginalized block before elimination (0: none).
  double regularization = 0.0;
  // Relative eigenvalue below which a direction of the blanket's information counts as uninformed.
  double prior_rank_tolerance = 1e-12;
  // Leave the prior's square root R, r0 to be computed when its value is first asked for
  // (cost::LinearPriorResidual::deferred): the result's sqrt_information and r0 stay empty and rank is -1, and an
  // indefinite blanket information is reported then, not here. For callers that take Gauss-Newton steps without
  // costs (StepOptions::evaluate_cost = false): the one-step filters.
  bool defer_square_root = false;
  // The prior's Jacobian stays R at any value (cost::LinearPriorResidual::set_fixed_jacobian; P2 eq. 18).
  bool fixed_prior_jacobian = false;
};

struct MarginalizationResult {
  std::vector<cost::VariableId> marginalized;
  std::vector<cost::VariableId> blanket;  // the prior's variables, in its column order
  std::vector<int> blanket_offsets;
  std::vector<cost::ResidualId> removed_residuals;
  int inactive_residuals = 0;             // residuals that could not be evaluated and were dropped
  cost::ResidualId prior = -1;            // -1 if the blanket is empty or uninformed
  Eigen::MatrixXd information;            // H' = J_K^T (I - P_M) J_K  (P1 eq. 9)
  Eigen::VectorXd gradient;               // b' = J_K^T (I - P_M) C(x*)
  Eigen::MatrixXd sqrt_information;       // R, rank x dim K, R^T R = H'
  Eigen::VectorXd r0;                     // R^T r0 = b'
  int rank = 0;
};

class Solver {
 public:
  explicit Solver(SolverOptions options = {}) : options_(options) {}

  StepResult gauss_newton_step(cost::Problem& problem, const StepOptions& step = {});
  StepResult levenberg_marquardt_step(cost::Problem& problem, const StepOptions& step = {});
  SolveSummary solve(cost::Problem& problem, const ConvergenceCriteria& criteria = {});
  MarginalizationResult marginalize(cost::Problem& problem, const std::vector<cost::VariableId>& ids,
                                    const MarginalizationOptions& options = {});
  // Joint covariance of `ids` (free variables) in their order, from J^T J over all free variables.
  Eigen::MatrixXd covariance(const cost::Problem& problem, const std::vector<cost::VariableId>& ids);
  // The covariance P1 Thm 4.1 / eq. (15) leaves after a Gauss-Newton step: (J^T J)^{-1} at that step's
  // linearization point x* (not at the new estimate), i.e. what an EKF update reports. Reuses the step's
  // factorization -- no relinearization, no refactorization -- when the last call on this solver was a
  // gauss_newton_step (also the last one of solve() with Gauss-Newton), or an accepted Levenberg-Marquardt step
  // damped by lambda <= kStepCovarianceMaxLambda (H + lambda diag(H): a relative change of at most lambda per
  // diagonal entry), on this problem and its structure has not changed since; otherwise it is covariance() at
  // the current values. `ids` must not be eliminated landmarks (those fall back to covariance() as well).
  Eigen::MatrixXd step_covariance(const cost::Problem& problem, const std::vector<cost::VariableId>& ids);
  static constexpr double kStepCovarianceMaxLambda = 1e-10;
  // J^T J over all free variables at the current values, in the returned ids/offsets order.
  Eigen::MatrixXd information(const cost::Problem& problem, std::vector<cost::VariableId>* ids,
                              std::vector<int>* offsets);

  double lambda() const { return lambda_; }
  void set_lambda(double lambda) { lambda_ = lambda; }
  const SolverOptions& options() const { return options_; }
  SolverOptions& options() { return options_; }

 private:
  StepResult step(cost::Problem& problem, const StepOptions& step, double lambda);
  const Ordering& free_ordering(const cost::Problem& problem, bool schur);
  void apply(cost::Problem& problem, const Ordering& o, const Eigen::VectorXd& delta);
  void restore(cost::Problem& problem, const Ordering& o);  // back to the values saved before apply()
  // The cost of the ordering's residuals at the current values (the sum Problem::cost(ids) takes), and the step's
  // robust_gap and reweighting_gain against robust_norms_ (x*'s).
  double cost_after_step(const cost::Problem& problem, const Ordering& o, StepResult& result) const;

  SolverOptions options_;
  double lambda_ = 1e-4;
  NormalEquations equations_;
  cost::ResidualLinearizer linearizer_;
  Ordering ordering_;
  std::uint64_t cached_problem_ = 0;
  std::uint64_t cached_version_ = ~0ull;
  bool cached_schur_ = false;
  Eigen::VectorXd delta_;
  std::vector<double> backup_;
  std::vector<cost::ResidualId> active_;
  std::vector<double> robust_norms_;  // per residual of the step's ordering: ||r||^2 at x* (NaN: no robust loss)
  // Whether equations_ holds the factorization of a Gauss-Newton step (or a nearly undamped LM step) on the cached problem.
  bool step_factor_valid_ = false;
  std::uint64_t step_problem_ = 0, step_version_ = 0;
};

}  // namespace slamlens::solve
