#pragma once
// Central-difference Jacobians of any ResidualBlock with respect to its variables' chart tangents,
// J_k(:, j) = (r(x_k [+] eps e_j) - r(x_k [+] -eps e_j)) / (2 eps). For tests and for checking new residuals;
// it allocates, so it is not for the hot path.
#include <vector>

#include <Eigen/Core>

#include "slamlens/cost/residual_block.hpp"

namespace slamlens::cost {

// Returns one residual_dim() x tangent_dim(k) matrix per variable. Throws std::runtime_error if the block
// cannot be evaluated at a perturbed point.
std::vector<Eigen::MatrixXd> numerical_jacobians(const ResidualBlock& block, const double* const* values,
                                                 const manifold::ChartKind* charts, double eps = 1e-6);

// The analytic Jacobians from evaluate(), in the same shapes.
std::vector<Eigen::MatrixXd> analytic_jacobians(const ResidualBlock& block, const double* const* values,
                                                const manifold::ChartKind* charts);

}  // namespace slamlens::cost
