#include "slamlens/cost/numerical_jacobian.hpp"

#include <stdexcept>

#include "slamlens/cost/variable_chart.hpp"

namespace slamlens::cost {

std::vector<Eigen::MatrixXd> numerical_jacobians(const ResidualBlock& block, const double* const* values,
                                                 const manifold::ChartKind* charts, double eps) {
  const int n = block.num_variables();
  const int m = block.residual_dim();
  std::vector<std::vector<double>> perturbed(n);
  std::vector<const double*> pointers(n);
  for (int k = 0; k < n; ++k) {
    perturbed[k].assign(values[k], values[k] + storage_dim(block.variable_kind(k)));
    pointers[k] = perturbed[k].data();
  }
  std::vector<Eigen::MatrixXd> jacobians;
  Eigen::VectorXd r_plus(m), r_minus(m);
  for (int k = 0; k < n; ++k) {
    const VariableKind kind = block.variable_kind(k);
    const int d = tangent_dim(kind);
    Eigen::MatrixXd J(m, d);
    Eigen::VectorXd delta = Eigen::VectorXd::Zero(d);
    for (int j = 0; j < d; ++j) {
      for (const double sign : {1.0, -1.0}) {
        delta.setZero();
        delta(j) = sign * eps;
        storage_plus(kind, charts[k], values[k], delta.data(), perturbed[k].data());
        double* r = sign > 0 ? r_plus.data() : r_minus.data();
        if (!block.evaluate(pointers.data(), charts, r, nullptr)) {
          throw std::runtime_error("numerical_jacobians: residual not defined at a perturbed point");
        }
      }
      J.col(j) = (r_plus - r_minus) / (2.0 * eps);
    }
    perturbed[k].assign(values[k], values[k] + storage_dim(kind));
    jacobians.push_back(J);
  }
  return jacobians;
}

std::vector<Eigen::MatrixXd> analytic_jacobians(const ResidualBlock& block, const double* const* values,
                                                const manifold::ChartKind* charts) {
  const int n = block.num_variables();
  std::vector<Eigen::MatrixXd> jacobians;
  std::vector<double*> pointers(n);
  for (int k = 0; k < n; ++k) jacobians.emplace_back(block.residual_dim(), tangent_dim(block.variable_kind(k)));
  for (int k = 0; k < n; ++k) pointers[k] = jacobians[k].data();
  Eigen::VectorXd r(block.residual_dim());
  if (!block.evaluate(values, charts, r.data(), pointers.data())) {
    throw std::runtime_error("analytic_jacobians: residual not defined at this point");
  }
  return jacobians;
}

}  // namespace slamlens::cost
