#include "slamlens/cost/linearized_residual.hpp"

#include "slamlens/cost/residual_linearizer.hpp"
#include "slamlens/cost/variable_chart.hpp"

namespace slamlens::cost {

std::unique_ptr<LinearPriorResidual> linearized_residual(const Problem& problem, const Residual& residual,
                                                         bool fixed_jacobian) {
  ResidualLinearizer linearizer;
  if (!linearizer.linearize(problem, residual)) return nullptr;
  const int rows = linearizer.dim();
  const std::size_t n = residual.variables.size();
  int cols = 0;
  for (VariableId id : residual.variables) cols += problem.variable(id).tangent();
  Eigen::MatrixXd R(rows, cols);
  Eigen::VectorXd r0 = Eigen::Map<const Eigen::VectorXd>(linearizer.residual(), rows);
  std::vector<VariableKind> kinds;
  std::vector<std::vector<double>> x_star;
  kinds.reserve(n);
  x_star.reserve(n);
  int offset = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const Variable& v = problem.variable(residual.variables[k]);
    const int d = v.tangent();
    R.middleCols(offset, d) = Eigen::Map<const Eigen::MatrixXd>(linearizer.jacobian(static_cast<int>(k)), rows, d);
    kinds.push_back(v.kind);
    if (v.has_first_estimate) {
      x_star.emplace_back(v.first_estimate.begin(), v.first_estimate.begin() + v.storage());
      double delta[kMaxTangentDim];
      storage_minus(v.kind, v.chart, v.value.data(), v.first_estimate.data(), delta);
      r0 -= R.middleCols(offset, d) * Eigen::Map<const Eigen::VectorXd>(delta, d);
    } else {
      x_star.emplace_back(v.value.begin(), v.value.begin() + v.storage());
    }
    offset += d;
  }
  auto frozen = std::make_unique<LinearPriorResidual>(std::move(kinds), std::move(x_star), std::move(R), std::move(r0));
  frozen->set_fixed_jacobian(fixed_jacobian);
  return frozen;
}

}  // namespace slamlens::cost
