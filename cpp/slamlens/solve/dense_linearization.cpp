#include "slamlens/solve/dense_linearization.hpp"

#include "slamlens/cost/residual_linearizer.hpp"
#include "slamlens/solve/ordering.hpp"

namespace slamlens::solve {

DenseLinearization linearize_dense(const cost::Problem& problem) {
  const Ordering o = make_free_ordering(problem, /*schur_landmarks=*/false);
  DenseLinearization out;
  out.ids = o.reduced;
  out.offsets = o.reduced_offset;
  int rows = 0;
  for (cost::ResidualId rid : o.residuals) rows += problem.residual(rid).block->residual_dim();
  out.J = Eigen::MatrixXd::Zero(rows, o.reduced_size);
  out.C = Eigen::VectorXd::Zero(rows);
  cost::ResidualLinearizer lin;
  int row = 0;
  for (cost::ResidualId rid : o.residuals) {
    const cost::Residual& r = problem.residual(rid);
    const int m = r.block->residual_dim();
    if (lin.linearize(problem, r)) {
      out.C.segment(row, m) = Eigen::Map<const Eigen::VectorXd>(lin.residual(), m);
      for (std::size_t k = 0; k < r.variables.size(); ++k) {
        const int s = o.find(r.variables[k]);
        if (s < 0 || s == Ordering::kNoColumn) continue;
        out.J.block(row, o.reduced_offset[s], m, o.reduced_dim[s]) =
            Eigen::Map<const Eigen::MatrixXd>(lin.jacobian(static_cast<int>(k)), m, o.reduced_dim[s]);
      }
    }
    row += m;
  }
  return out;
}

}  // namespace slamlens::solve
