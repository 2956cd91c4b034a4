#pragma once
// Linearizes one residual of a Problem at the current values into reused buffers:
//   r = sqrt(w) r(x),  J_k = sqrt(w) d r / d d_k,  w = rho'(||r(x)||^2)  (loss_function.hpp),
// with J_k evaluated at the variable's first estimate when it has one (FEJ) and r always at the current value.
// After the buffers have grown to the largest block, nothing is allocated.
#include <vector>

#include "slamlens/cost/problem.hpp"

namespace slamlens::cost {

class ResidualLinearizer {
 public:
  // Returns false (and leaves the buffers undefined) if the block is not defined at these values; throws if
  // it returns a non-finite residual or Jacobian.
  bool linearize(const Problem& problem, const Residual& residual);

  int dim() const { return dim_; }
  const double* residual() const { return r_.data(); }
  // residual_dim x tangent_dim(k), column-major.
  const double* jacobian(int k) const { return jacobian_pointers_[k]; }
  // rho(||r||^2), the block's contribution to the cost.
  double cost() const { return cost_; }
  // ||r||^2, whitened, before the robust loss.
  double squared_norm() const { return squared_norm_; }

 private:
  int dim_ = 0;
  double cost_ = 0.0;
  double squared_norm_ = 0.0;
  std::vector<double> r_, r_scratch_, jacobians_;
  std::vector<double*> jacobian_pointers_;
  std::vector<const double*> values_, jacobian_values_;
  std::vector<manifold::ChartKind> charts_;
};

}  // namespace slamlens::cost
