// Solver::gauss_newton_step, levenberg_marquardt_step and solve (P1 Alg. 3, Thm 4.1, App. B4 eq. 14-15).
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include <Eigen/Cholesky>

#include "slamlens/cost/linear_prior.hpp"
#include "slamlens/cost/variable_chart.hpp"
#include "slamlens/solve/checked_cholesky.hpp"
#include "slamlens/solve/solver.hpp"

namespace slamlens::solve {

namespace {

// A step whose model gain is at the cost's round-off: nothing is left to gain, so the step's rejection (the cost
// not lower, by round-off) says nothing about the model's trust region.
bool gains_only_roundoff(const StepResult& r) {
  constexpr double kRoundoffGain = 1e-12;
  return r.predicted_decrease <= kRoundoffGain * std::max(r.cost_before, 1.0);
}

}  // namespace

const Ordering& Solver::free_ordering(const cost::Problem& problem, bool schur) {
  if (cached_problem_ != problem.instance_id() || cached_version_ != problem.structure_version() ||
      cached_schur_ != schur) {
    ordering_ = make_free_ordering(problem, schur);
    // Above dense_limit (the envelope / sparse factorizations), landmarks that would widen the band stay in the
    // reduced system, each after its last observer (long_span_landmarks): the same solution, a narrow envelope.
    if (schur && ordering_.reduced_size > options_.dense_limit) {
      const std::vector<cost::VariableId> kept = long_span_landmarks(problem, ordering_);
      keep_in_reduced(problem, ordering_, kept);
    }
    cached_problem_ = problem.instance_id();
    cached_version_ = problem.structure_version();
    cached_schur_ = schur;
  }
  return ordering_;
}

void Solver::apply(cost::Problem& problem, const Ordering& o, const Eigen::VectorXd& delta) {
  double out[cost::kMaxStorageDim];
  for (std::size_t i = 0; i < o.reduced.size(); ++i) {
    const cost::Variable& v = problem.variable(o.reduced[i]);
    cost::storage_plus(v.kind, v.chart, v.value.data(), delta.data() + o.reduced_offset[i], out);
    problem.set_value(v.id, out);
  }
  for (std::size_t l = 0; l < o.landmarks.size(); ++l) {
    const cost::Variable& v = problem.variable(o.landmarks[l]);
    cost::storage_plus(v.kind, v.chart, v.value.data(), delta.data() + o.reduced_size + 3 * l, out);
    problem.set_value(v.id, out);
  }
}

double Solver::cost_after_step(const cost::Problem& problem, const Ordering& o, StepResult& result) const {
  double cost = 0.0;
  for (std::size_t i = 0; i < o.residuals.size(); ++i) {
    const cost::LossFunction& loss = o.residual(problem, i).loss;
    const double s1 = problem.squared_norm(o.residuals[i]);
    cost += loss.rho(s1);
    const double s0 = robust_norms_[i];
    if (std::isnan(s0)) continue;
    const double w0 = loss.weight(s0), w1 = loss.weight(s1);
    result.robust_gap += loss.rho(s0) - loss.rho(s1) - w0 * (s0 - s1);
    if (w1 > 0.0) result.reweighting_gain += (w1 - w0) * (w1 - w0) * s1 / w1;
  }
  return cost;
}

void Solver::restore(cost::Problem& problem, const Ordering& o) {
  std::size_t at = 0;
  for (const auto* ids : {&o.reduced, &o.landmarks}) {
    for (cost::VariableId id : *ids) {
      problem.set_value(id, backup_.data() + at);
      at += problem.variable(id).storage();
    }
  }
}

StepResult Solver::step(cost::Problem& problem, const StepOptions& opts, double lambda) {
  const bool full = opts.want_information || opts.replace_with_prior;
  // The information over all free variables needs the landmarks kept in the system.
  const Ordering& o = free_ordering(problem, options_.schur_landmarks && !full);
  StepResult result;
  result.lambda = lambda;
  result.ids = o.reduced;
  result.offsets = o.reduced_offset;
  const bool dense = full || o.reduced_size <= options_.dense_limit;
  step_factor_valid_ = false;
  equations_.reset(problem, o, dense);
  // Levenberg-Marquardt accepts a step by its cost; a plain Gauss-Newton step needs it only when asked.
  const bool want_cost = opts.evaluate_cost || lambda > 0.0;
  result.cost_before = equations_.accumulate(problem, o, linearizer_, &active_, want_cost, &robust_norms_);
  if (!want_cost) result.cost_before = std::numeric_limits<double>::quiet_NaN();
  if (o.total_size() == 0) {
    result.cost_after = result.cost_before;
    return result;
  }
  if (opts.want_information) result.information = equations_.reduced_H_full();
  if (opts.replace_with_prior && !opts.want_information) result.information = equations_.reduced_H_full();
  if (lambda > 0.0) equations_.add_damping(lambda);
  equations_.schur_eliminate_landmarks(o, options_.rank_tolerance);
  equations_.solve(o, options_.rank_tolerance, delta_);
  result.step_norm = delta_.norm();
  result.predicted_decrease = equations_.model_decrease(delta_);
  // Damping below kStepCovarianceMaxLambda perturbs each diagonal entry by that fraction: its factor still serves
  // step_covariance() (an LM solve near convergence has shrunk lambda to 1e-12).
  step_factor_valid_ = lambda <= kStepCovarianceMaxLambda;

  backup_.clear();
  for (cost::VariableId id : o.reduced) {
    const cost::Variable& v = problem.variable(id);
    backup_.insert(backup_.end(), v.value.begin(), v.value.begin() + v.storage());
  }
  for (cost::VariableId id : o.landmarks) {
    const cost::Variable& v = problem.variable(id);
    backup_.insert(backup_.end(), v.value.begin(), v.value.begin() + v.storage());
  }
  apply(problem, o, delta_);
  result.cost_after = want_cost ? cost_after_step(problem, o, result) : std::numeric_limits<double>::quiet_NaN();
  if (lambda > 0.0 && !(result.cost_after < result.cost_before)) {
    restore(problem, o);  // LM: reject, back to x*
    step_factor_valid_ = false;
    result.accepted = false;
    result.cost_after = result.cost_before;
    return result;
  }
  if (opts.replace_with_prior) {
    Eigen::LLT<Eigen::MatrixXd, Eigen::Upper> llt;
    checked_llt(result.information, o.reduced_row_owner(), options_.rank_tolerance,
                "Gauss-Newton step: information of the replaced residuals", llt);
    std::vector<cost::VariableKind> kinds;
    std::vector<std::vector<double>> mean;
    for (cost::VariableId id : o.reduced) {
      const cost::Variable& v = problem.variable(id);
      kinds.push_back(v.kind);
      mean.emplace_back(v.value.begin(), v.value.begin() + v.storage());
    }
    const Eigen::MatrixXd R = llt.matrixU();
    for (cost::ResidualId rid : active_) problem.remove_residual(rid);
    step_factor_valid_ = false;  // the structure changes below; the factor stays the replaced residuals'
    result.prior = problem.add_residual(
        std::make_unique<cost::LinearPriorResidual>(std::move(kinds), std::move(mean), R,
                                                    Eigen::VectorXd::Zero(R.rows()), result.information),
        o.reduced);
  }
  if (!opts.want_information) result.information.resize(0, 0);
  return result;
}

StepResult Solver::gauss_newton_step(cost::Problem& problem, const StepOptions& opts) {
  return step(problem, opts, 0.0);
}

StepResult Solver::levenberg_marquardt_step(cost::Problem& problem, const StepOptions& opts) {
  StepResult r = step(problem, opts, lambda_);
  // Marquardt's schedule: shrink the damping after a successful step, grow it after a rejected one -- unless
  // the step was rejected by round-off. Grown at every converged frame (an IMU-only stand-still's cost is
  // round-off), the damping would make the first real measurements' step a no-op.
  if (r.accepted) {
    lambda_ = std::max(lambda_ / 10.0, 1e-12);
  } else if (!gains_only_roundoff(r)) {
    lambda_ *= 10.0;
  }
  return r;
}

SolveSummary Solver::solve(cost::Problem& problem, const ConvergenceCriteria& criteria) {
  SolveSummary s;
  if (problem.num_residuals() == 0) {
    s.converged = true;
    s.reason = "empty";
    return s;
  }
  double lambda_before_rejections = lambda_;  // LM: the damping before the current run of rejected steps
  for (s.iterations = 1; s.iterations <= criteria.max_iterations; ++s.iterations) {
    const StepResult r =
        criteria.levenberg_marquardt ? levenberg_marquardt_step(problem) : gauss_newton_step(problem);
    // The first step's linearization evaluated the cost at the start: no separate pass over the residuals.
    if (s.iterations == 1) s.initial_cost = s.final_cost = r.cost_before;
    if (!criteria.levenberg_marquardt && r.cost_after > r.cost_before * (1.0 + 1e-12) + 1e-300) {
      // A Gauss-Newton step that increases the cost: undo it and report (LM would have damped it).
      s.reason = "cost_increased";
      restore(problem, ordering_);
      s.final_cost = problem.cost();
      return s;
    }
    s.final_cost = r.cost_after;
    if (!r.accepted) {
      // Near the minimum no step can lower the cost beyond round-off: a rejected step that is already tiny, or
      // whose model gains only round-off, means there is nothing left to gain. The damping its run of rejections
      // grew is not what the next solve should start from (see levenberg_marquardt_step).
      if (r.step_norm <= criteria.step_tolerance || gains_only_roundoff(r)) {
        lambda_ = lambda_before_rejections;
        s.converged = true;
        s.reason = r.step_norm <= criteria.step_tolerance ? "step" : "cost";
        return s;
      }
      if (lambda_ > 1e16) {
        s.reason = "lambda_overflow";
        return s;
      }
      continue;
    }
    lambda_before_rejections = lambda_;
    if (r.step_norm <= criteria.step_tolerance) {
      s.converged = true;
      s.reason = "step";
      return s;
    }
    if (r.cost_before - r.cost_after <= criteria.relative_cost_tolerance * r.cost_before) {
      s.converged = true;
      s.reason = "cost";
      return s;
    }
    if (criteria.model_tolerance > 0.0 &&
        std::abs(r.cost_before - r.cost_after - r.robust_gap - r.predicted_decrease) + r.reweighting_gain <=
            criteria.model_tolerance * r.cost_before) {
      s.converged = true;
      s.reason = "model";
      return s;
    }
  }
  s.iterations = criteria.max_iterations;
  s.reason = "max_iterations";
  return s;
}

}  // namespace slamlens::solve
