// The Gauss-Newton move (P1 Alg. 3): one step or steps until converged, chi-square gating and the re-solve,
// what a step does with a landmark it finds undetermined, and a rank deficiency in the user's terms.
#include <algorithm>
#include <cstdio>

#include "slamlens/estimators/policies.hpp"
#include "slamlens/estimators/running_cost.hpp"

namespace slamlens::estimators {

int RunningCost::update(FrameResult& result, LandmarkPolicy& policy) {
  int iterations = 0;
  auto solve_once = [&](bool resolve) {
    if (settings_.until_converged()) {
      solve::ConvergenceCriteria criteria;
      criteria.max_iterations = settings_.max_iterations;
      criteria.relative_cost_tolerance = settings_.cost_tolerance;
      criteria.model_tolerance = settings_.model_tolerance;
      criteria.levenberg_marquardt = settings_.levenberg_marquardt();
      iterations += solver_.solve(problem_, criteria).iterations;
    } else {
      if (settings_.incremental_batch()) {
        solve::IncrementalOptions options;
        options.relinearize_threshold = settings_.relinearize_threshold;
        options.rank_tolerance = solver_.options().rank_tolerance;
        options.resolve = resolve;
        options.defer_estimates = settings_.defer_estimates;
        result.incremental += incremental_.step(problem_, options);
      } else if (settings_.levenberg_marquardt()) {
        solver_.levenberg_marquardt_step(problem_);
      } else {
        // One step per update uses no cost: the priors' square roots stay deferred (marginalize_variables).
        solve::StepOptions step;
        step.evaluate_cost = false;
        solver_.gauss_newton_step(problem_, step);
      }
      ++iterations;
    }
  };
  // A landmark whose views are (nearly) degenerate -- low parallax in a mono window, views lost to OKVIS'
  // dropped terms, or views removed by the gate -- makes its 3x3 block singular; it is dropped (counted in
  // landmarks_undetermined) and the step retried. Each retry removes at least one landmark.
  // A reduced system that is only numerically indefinite (states named, no landmark to drop: an ill-conditioned
  // step, seen with 10 % outliers in swf) gets one damped Levenberg-Marquardt step instead, which is positive
  // definite; a preset that already damps reports it.
  auto steps = [&](bool resolve) {
    for (;;) {
      try {
        solve_once(resolve);
        return;
      } catch (const solve::RankDeficientError& e) {
        const int dropped = drop_undetermined_landmarks(e.variables());
        if (dropped == 0) {
          if (settings_.levenberg_marquardt()) throw;
          incremental_.finish(problem_);  // from the values a step that wrote everything would have left
          solver_.levenberg_marquardt_step(problem_);
          incremental_.reset();  // the values moved outside its system
          ++iterations;
          return;
        }
        result.landmarks_undetermined += dropped;
        result.landmarks_used -= std::min(result.landmarks_used, dropped);
      }
    }
  };
  steps(false);
  // The gate reads only the newest frame's views: a deferring incremental step wrote their estimates, and the
  // re-solve or finish() writes the rest.
  if (policy.gate_outliers(*this, result) > 0) {
    steps(true);
  } else if (settings_.incremental_batch()) {
    incremental_.finish(problem_);
  }
  policy.measure_visual_terms(*this, result);
  // The next marginalization and the next frame's steps use intervals preintegrated near the new biases.
  result.reintegrations += reintegrate_moved_intervals();
  return iterations;
}

// An undetermined landmark is removed with its reprojections; one a marginalization prior also holds is
// marginalized instead (its information in the prior is kept on the prior's other variables; the undetermined
// directions get the vanishing regularization of marginalize_variables).
int RunningCost::drop_undetermined_landmarks(const std::vector<cost::VariableId>& variables) {
  int dropped = 0;
  std::vector<std::int64_t> held_by_priors;
  for (cost::VariableId id : variables) {
    if (id < kLandmarkBase || !problem_.has_variable(id)) continue;
    auto it = tracks_.find(id - kLandmarkBase);
    if (it == tracks_.end()) continue;
    bool has_prior = false;
    for (cost::ResidualId r : problem_.variable(id).residuals) has_prior |= is_linear_prior(problem_, r);
    if (has_prior) {
      held_by_priors.push_back(it->first);
      ++dropped;
      continue;
    }
    for (TrackObservation& o : it->second.observations) {
      if (o.residual >= 0) problem_.remove_residual(o.residual);
      o.residual = -1;
    }
    problem_.remove_variable(id);
    tracks_.erase(it);
    ++dropped;
  }
  if (!held_by_priors.empty()) marginalize_landmarks(held_by_priors);
  return dropped;
}

std::string RunningCost::describe_variable(cost::VariableId id) const {
  auto frame_text = [&](std::int64_t frame) {
    std::string text = "frame " + std::to_string(frame);
    for (const WindowState& w : window_) {
      if (w.frame != frame) continue;
      char t[32];
      std::snprintf(t, sizeof t, " (t = %.2f s)", w.t);
      text += t;
    }
    return text;
  };
  if (id >= kLandmarkBase) {
    const std::int64_t landmark = id - kLandmarkBase;
    std::string text = "landmark " + std::to_string(landmark);
    const auto it = tracks_.find(landmark);
    if (it != tracks_.end() && !it->second.observations.empty()) {
      const auto& obs = it->second.observations;
      text += " (seen by frames " + std::to_string(obs.front().frame) + "-" + std::to_string(obs.back().frame) + ")";
    }
    return text;
  }
  if (id >= kCloneBase) {
    return std::string((id - kCloneBase) % 2 ? "the velocity of " : "the pose of ") + frame_text((id - kCloneBase) / 2);
  }
  return std::string(id % 2 ? "the IMU biases of " : "the state of ") + frame_text(id / 2);
}

std::string RunningCost::describe_rank_deficiency(const solve::RankDeficientError& e) const {
  std::string names;
  const std::size_t shown = std::min<std::size_t>(e.variables().size(), 5);
  for (std::size_t i = 0; i < shown; ++i) names += (i ? ", " : "") + describe_variable(e.variables()[i]);
  if (e.variables().size() > shown) names += " and " + std::to_string(e.variables().size() - shown) + " more";
  return e.context() + ": " + names + " not determined by the measurements";
}

}  // namespace slamlens::estimators
