#include "slamlens/cost/residual_linearizer.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace slamlens::cost {

bool ResidualLinearizer::linearize(const Problem& problem, const Residual& residual) {
  const ResidualBlock& block = *residual.block;
  const std::size_t n = residual.variables.size();
  dim_ = block.residual_dim();
  values_.resize(n);
  jacobian_values_.resize(n);
  charts_.resize(n);
  jacobian_pointers_.resize(n);
  int columns = 0;
  bool uses_first_estimate = false;
  for (std::size_t k = 0; k < n; ++k) {
    const Variable& v = problem.variable(residual.variables[k]);
    values_[k] = v.value.data();
    jacobian_values_[k] = v.has_first_estimate ? v.first_estimate.data() : v.value.data();
    uses_first_estimate = uses_first_estimate || v.has_first_estimate;
    charts_[k] = v.chart;
    columns += v.tangent();
  }
  if (r_.size() < static_cast<std::size_t>(dim_)) {
    r_.resize(dim_);
    r_scratch_.resize(dim_);
  }
  if (jacobians_.size() < static_cast<std::size_t>(dim_ * columns)) jacobians_.resize(dim_ * columns);
  int offset = 0;
  for (std::size_t k = 0; k < n; ++k) {
    jacobian_pointers_[k] = jacobians_.data() + offset;
    offset += dim_ * tangent_dim(block.variable_kind(static_cast<int>(k)));
  }
  if (uses_first_estimate) {
    if (!block.evaluate(values_.data(), charts_.data(), r_.data(), nullptr)) return false;
    if (!block.evaluate(jacobian_values_.data(), charts_.data(), r_scratch_.data(), jacobian_pointers_.data())) {
      return false;
    }
  } else if (!block.evaluate(values_.data(), charts_.data(), r_.data(), jacobian_pointers_.data())) {
    return false;
  }
  double s = 0.0;
  for (int i = 0; i < dim_; ++i) s += r_[i] * r_[i];
  for (int i = 0; i < dim_ * columns; ++i) s += 0.0 * jacobians_[i];  // propagates a NaN/inf Jacobian entry into s
  if (!std::isfinite(s)) {
    throw std::runtime_error("residual " + std::to_string(residual.id) +
                             " has a non-finite value or Jacobian at the current values");
  }
  squared_norm_ = s;
  cost_ = residual.loss.rho(s);
  if (residual.loss.kind != LossFunction::Kind::Trivial) {
    const double scale = std::sqrt(residual.loss.weight(s));
    for (int i = 0; i < dim_; ++i) r_[i] *= scale;
    for (int i = 0; i < dim_ * columns; ++i) jacobians_[i] *= scale;
  }
  return true;
}

}  // namespace slamlens::cost
