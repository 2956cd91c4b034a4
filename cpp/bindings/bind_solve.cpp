// slamlens._core.solve: Gauss-Newton / Levenberg-Marquardt steps, marginalization, covariance (solver.hpp).
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <stdexcept>

#include "bindings.hpp"
#include "slamlens/solve/dense_linearization.hpp"
#include "slamlens/solve/errors.hpp"
#include "slamlens/solve/solver.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace slamlens::bindings {

void bind_solve(nb::module_& m) {
  using solve::Solver;
  // RankDeficientError(message) with .variables, the ids to blame (a ValueError).
  // A raw pointer kept for the process lifetime: a static nb::object would be released after finalization.
  static PyObject* rank_error = PyErr_NewException("slamlens._core.solve.RankDeficientError", PyExc_ValueError, nullptr);
  m.attr("RankDeficientError") = nb::borrow(rank_error);
  nb::register_exception_translator([](const std::exception_ptr& p, void*) {
    try {
      std::rethrow_exception(p);
    } catch (const solve::RankDeficientError& e) {
      nb::object error = nb::borrow(rank_error)(e.what());
      error.attr("variables") = nb::cast(e.variables());
      PyErr_SetObject(rank_error, error.ptr());
    }
  });

  nb::class_<solve::StepResult>(m, "StepResult")
      .def_ro("cost_before", &solve::StepResult::cost_before)
      .def_ro("cost_after", &solve::StepResult::cost_after)
      .def_ro("step_norm", &solve::StepResult::step_norm)
      .def_ro("predicted_decrease", &solve::StepResult::predicted_decrease)
      .def_ro("robust_gap", &solve::StepResult::robust_gap)
      .def_ro("reweighting_gain", &solve::StepResult::reweighting_gain)
      .def_ro("accepted", &solve::StepResult::accepted)
      .def_ro("damping", &solve::StepResult::lambda)
      .def_ro("ids", &solve::StepResult::ids)
      .def_ro("offsets", &solve::StepResult::offsets)
      .def_ro("information", &solve::StepResult::information)
      .def_ro("prior", &solve::StepResult::prior);

  nb::class_<solve::SolveSummary>(m, "SolveSummary")
      .def_ro("iterations", &solve::SolveSummary::iterations)
      .def_ro("initial_cost", &solve::SolveSummary::initial_cost)
      .def_ro("final_cost", &solve::SolveSummary::final_cost)
      .def_ro("converged", &solve::SolveSummary::converged)
      .def_ro("reason", &solve::SolveSummary::reason);

  nb::class_<solve::MarginalizationResult>(m, "MarginalizationResult")
      .def_ro("marginalized", &solve::MarginalizationResult::marginalized)
      .def_ro("blanket", &solve::MarginalizationResult::blanket)
      .def_ro("blanket_offsets", &solve::MarginalizationResult::blanket_offsets)
      .def_ro("removed_residuals", &solve::MarginalizationResult::removed_residuals)
      .def_ro("inactive_residuals", &solve::MarginalizationResult::inactive_residuals)
      .def_ro("prior", &solve::MarginalizationResult::prior)
      .def_ro("information", &solve::MarginalizationResult::information)
      .def_ro("gradient", &solve::MarginalizationResult::gradient)
      .def_ro("sqrt_information", &solve::MarginalizationResult::sqrt_information)
      .def_ro("r0", &solve::MarginalizationResult::r0)
      .def_ro("rank", &solve::MarginalizationResult::rank);

  nb::class_<Solver>(m, "Solver", "Gauss-Newton and marginalization steps on a Problem, with reused buffers")
      .def(
          "__init__",
          [](Solver* self, bool schur_landmarks, int dense_limit, double rank_tolerance) {
            new (self) Solver(solve::SolverOptions{schur_landmarks, dense_limit, rank_tolerance});
          },
          "schur_landmarks"_a = true, "dense_limit"_a = 1000, "rank_tolerance"_a = 1e-12)
      .def(
          "gn_step",
          [](Solver& s, cost::Problem& p, bool want_information, bool replace_with_prior, bool evaluate_cost) {
            return s.gauss_newton_step(p, solve::StepOptions{want_information, replace_with_prior, evaluate_cost});
          },
          "problem"_a, "want_information"_a = false, "replace_with_prior"_a = false, "evaluate_cost"_a = true,
          "One Gauss-Newton step (P1 Alg. 3); evaluate_cost=False: no costs (NaN), deferred priors stay deferred")
      .def(
          "lm_step",
          [](Solver& s, cost::Problem& p, bool want_information) {
            return s.levenberg_marquardt_step(p, solve::StepOptions{want_information, false});
          },
          "problem"_a, "want_information"_a = false, "One Levenberg-Marquardt step with the solver's damping")
      .def_prop_rw("damping", &Solver::lambda, &Solver::set_lambda)
      .def(
          "solve",
          [](Solver& s, cost::Problem& p, int max_iterations, double step_tolerance, double relative_cost_tolerance,
             const std::string& method, double model_tolerance) {
            if (method != "gn" && method != "lm") {
              throw std::invalid_argument("solve: method must be 'gn' or 'lm', got '" + method + "'");
            }
            solve::ConvergenceCriteria criteria;
            criteria.max_iterations = max_iterations;
            criteria.step_tolerance = step_tolerance;
            criteria.relative_cost_tolerance = relative_cost_tolerance;
            criteria.levenberg_marquardt = method == "lm";
            criteria.model_tolerance = model_tolerance;
            return s.solve(p, criteria);
          },
          "problem"_a, "max_iterations"_a = 50, "step_tolerance"_a = 1e-10, "relative_cost_tolerance"_a = 1e-12,
          "method"_a = "gn", "model_tolerance"_a = 0.0,
          "Steps until ||d|| <= step_tolerance or the relative cost decrease <= tolerance (or, model_tolerance > 0, "
          "the linear model predicted the decrease to that fraction of the cost)")
      .def(
          "marginalize",
          [](Solver& s, cost::Problem& p, const std::vector<cost::VariableId>& ids, bool fej, double regularization,
             double prior_rank_tolerance, bool defer_square_root, bool fixed_prior_jacobian) {
            return s.marginalize(p, ids,
                                 solve::MarginalizationOptions{fej, regularization, prior_rank_tolerance,
                                                               defer_square_root, fixed_prior_jacobian});
          },
          "problem"_a, "ids"_a, "first_estimate_jacobians"_a = false, "regularization"_a = 0.0,
          "prior_rank_tolerance"_a = 1e-12, "defer_square_root"_a = false, "fixed_prior_jacobian"_a = false,
          "Marginalization step (P1 Alg. 4): remove `ids`, leave a linear prior (defer_square_root: its R, r0 "
          "computed when its value is first asked for; fixed_prior_jacobian: its Jacobian stays R)")
      .def("covariance", &Solver::covariance, "problem"_a, "ids"_a,
           "Joint covariance of `ids`, blocks of (J^T J)^{-1} at the current values")
      .def("step_covariance", &Solver::step_covariance, "problem"_a, "ids"_a,
           "Covariance of `ids` at the last Gauss-Newton step's linearization point, from its factorization "
           "when the problem is unchanged since (P1 eq. 15); else covariance()")
      .def(
          "information",
          [](Solver& s, const cost::Problem& p) {
            std::vector<cost::VariableId> ids;
            std::vector<int> offsets;
            Eigen::MatrixXd H = s.information(p, &ids, &offsets);
            return nb::make_tuple(ids, offsets, H);
          },
          "problem"_a, "(ids, offsets, J^T J) over all free variables at the current values");

  m.def(
      "linearize",
      [](const cost::Problem& p) {
        const solve::DenseLinearization d = solve::linearize_dense(p);
        return nb::make_tuple(d.ids, d.offsets, d.J, d.C);
      },
      "problem"_a, "(ids, offsets, J, C): dense stacked Jacobian and whitened residual at the current values");
}

}  // namespace slamlens::bindings
