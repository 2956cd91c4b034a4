#pragma once
// Python access to any cost::ResidualBlock subclass, for tests and checks: evaluate (residual and analytic
// Jacobians) and central-difference Jacobians, with variables as lists of storage vectors and chart names.
// (The block classes are bound without a Python base class, so that the cost layer's own bindings stay free
// to register ResidualBlock.)
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "slamlens/cost/numerical_jacobian.hpp"
#include "slamlens/cost/problem.hpp"
#include "slamlens/cost/residual_block.hpp"

namespace slamlens::bindings {

struct BlockInputs {
  std::vector<const double*> values;
  std::vector<manifold::ChartKind> charts;
};

inline BlockInputs block_inputs(const cost::ResidualBlock& block, const std::vector<Eigen::VectorXd>& values,
                                const std::vector<std::string>& charts) {
  const int n = block.num_variables();
  if (static_cast<int>(values.size()) != n || static_cast<int>(charts.size()) != n) {
    throw std::invalid_argument("expected " + std::to_string(n) + " variable values and " + std::to_string(n) +
                                " chart names");
  }
  BlockInputs in;
  for (int k = 0; k < n; ++k) {
    const int dim = cost::storage_dim(block.variable_kind(k));
    if (values[k].size() != dim) {
      throw std::invalid_argument("variable " + std::to_string(k) + ": expected storage of " + std::to_string(dim) +
                                  " doubles, got " + std::to_string(values[k].size()));
    }
    in.values.push_back(values[k].data());
    in.charts.push_back(manifold::parse_chart_kind(charts[k]));
  }
  return in;
}

template <typename Block, typename... Extra>
void add_residual_block_methods(nanobind::class_<Block, Extra...>& cls) {
  namespace nb = nanobind;
  using namespace nb::literals;
  cls.def_prop_ro("residual_dim", &Block::residual_dim)
      .def_prop_ro("num_variables", &Block::num_variables)
      .def(
          "evaluate",
          [](const Block& b, const std::vector<Eigen::VectorXd>& values, const std::vector<std::string>& charts) {
            const BlockInputs in = block_inputs(b, values, charts);
            Eigen::VectorXd r(b.residual_dim());
            if (!b.evaluate(in.values.data(), in.charts.data(), r.data(), nullptr)) {
              throw std::invalid_argument("residual not defined at these values (e.g. point behind the camera)");
            }
            return std::make_tuple(r, cost::analytic_jacobians(b, in.values.data(), in.charts.data()));
          },
          "values"_a, "charts"_a, "(whitened residual, list of analytic Jacobians, one per variable)")
      .def(
          "is_valid",
          [](const Block& b, const std::vector<Eigen::VectorXd>& values, const std::vector<std::string>& charts) {
            const BlockInputs in = block_inputs(b, values, charts);
            Eigen::VectorXd r(b.residual_dim());
            return b.evaluate(in.values.data(), in.charts.data(), r.data(), nullptr);
          },
          "values"_a, "charts"_a, "whether evaluate() succeeds (False e.g. behind the camera)")
      .def(
          "numerical_jacobians",
          [](const Block& b, const std::vector<Eigen::VectorXd>& values, const std::vector<std::string>& charts,
             double eps) {
            const BlockInputs in = block_inputs(b, values, charts);
            return cost::numerical_jacobians(b, in.values.data(), in.charts.data(), eps);
          },
          "values"_a, "charts"_a, "eps"_a = 1e-6, "central-difference Jacobians w.r.t. each chart tangent");
}

// block.add_to(problem, ids): a copy of the block as a residual of `problem` (for tests that build problems
// from model residuals in Python).
template <typename Block, typename... Extra>
void add_to_problem_method(nanobind::class_<Block, Extra...>& cls) {
  using namespace nanobind::literals;
  cls.def(
      "add_to",
      [](const Block& b, cost::Problem& problem, const std::vector<cost::VariableId>& ids) {
        return problem.add_residual(std::make_unique<Block>(b), ids);
      },
      "problem"_a, "ids"_a, "add a copy of this block to `problem` on the variables `ids`; returns its residual id");
}

}  // namespace slamlens::bindings
