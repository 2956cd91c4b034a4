#pragma once
// The stacked, whitened residual C(x*) and its Jacobian J w.r.t. all free variables' chart tangents, as dense
// matrices: the objects of P1's formulas (Thm 4.1, eq. 9). For tests and research, not the hot path.
#include <vector>

#include <Eigen/Core>

#include "slamlens/cost/problem.hpp"

namespace slamlens::solve {

struct DenseLinearization {
  std::vector<cost::VariableId> ids;  // column blocks, in order
  std::vector<int> offsets;
  Eigen::MatrixXd J;
  Eigen::VectorXd C;
};

DenseLinearization linearize_dense(const cost::Problem& problem);

}  // namespace slamlens::solve
