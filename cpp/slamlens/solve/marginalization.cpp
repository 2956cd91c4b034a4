// Solver::marginalize: P1 Alg. 4 / Thm 4.2. With H = J^T J and b = J^T C of the residuals touching x_M,
// linearized at the current values x*,
//     H' = H_KK - H_KM H_MM^{-1} H_MK = J_K^T (I - J_M (J_M^T J_M)^{-1} J_M^T) J_K      (eq. 9)
//     b' = b_K  - H_KM H_MM^{-1} b_M  = J_K^T (I - J_M (J_M^T J_M)^{-1} J_M^T) C(x*),
// so min_{x_M} ||C||^2 = ||R (x_K [-] x_K*) + r0||^2 + const with R^T R = H', R^T r0 = b'. The mean of that prior
// alone is x_K* [+] (-H'^{-1} b') (eq. 10) when H' is invertible. Landmarks in x_M are eliminated block by block.
#include <algorithm>
#include <memory>
#include <set>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "slamlens/cost/linear_prior.hpp"
#include "slamlens/cost/variable_chart.hpp"
#include "slamlens/solve/checked_cholesky.hpp"
#include "slamlens/solve/errors.hpp"
#include "slamlens/solve/pivoted_cholesky.hpp"
#include "slamlens/solve/solver.hpp"

namespace slamlens::solve {

namespace {

// R (rank x n) and r0 with R^T R = H, R^T r0 = b: Cholesky when H is definite, else pivoted Cholesky, else (H
// indefinite beyond round-off) its positive eigenpairs. Returns whether R^T R equals H to rank_tolerance
// relative -- not so in the last case, where eigenvalues down to -1e-9 of the largest are dropped.
bool square_root_dense(const Eigen::MatrixXd& H, const Eigen::VectorXd& b, double pivot_tolerance,
                       double rank_tolerance, const std::vector<cost::VariableId>& row_owner, Eigen::MatrixXd& R,
                       Eigen::VectorXd& r0) {
  Eigen::LLT<Eigen::MatrixXd, Eigen::Upper> llt(H);
  bool definite = llt.info() == Eigen::Success;
  for (Eigen::Index i = 0; i < H.rows() && definite; ++i) {
    definite = llt.matrixU()(i, i) * llt.matrixU()(i, i) > pivot_tolerance * H(i, i);
  }
  if (definite) {
    R = llt.matrixU();
    r0 = llt.matrixL().solve(b);
    return true;
  }
  // Semidefinite (uninformed directions, frequent for priors over landmarks): pivoted Cholesky P H P^T = R_p^T R_p,
  // R = R_p P (columns back in H's order), r0 = R_11^{-T} (P b)_head -- the first `rank` rows of R^T r0 = b; the
  // others hold to the dropped remainder when b lies in H's range, as a marginalization's gradient does.
  PivotedCholesky pc;
  if (pivoted_cholesky(H, rank_tolerance, 1e-9, pc)) {
    const Eigen::Index r = pc.rank;
    R.setZero(r, H.cols());
    Eigen::VectorXd Pb(r);
    for (Eigen::Index j = 0; j < H.cols(); ++j) R.col(pc.perm[j]) = pc.R.col(j);
    for (Eigen::Index j = 0; j < r; ++j) Pb(j) = b(pc.perm[j]);
    r0 = pc.R.leftCols(r).triangularView<Eigen::Upper>().transpose().solve(Pb);
    return true;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(H);
  const Eigen::VectorXd& lambda = eig.eigenvalues();
  const double top = std::max(lambda.cwiseAbs().maxCoeff(), 1e-300);
  // Round-off leaves eigenvalues of a PSD Schur complement at about -1e-16 top; clearly negative ones mean the
  // linearization (e.g. robust weights) produced an indefinite system.
  if (lambda.minCoeff() < -1e-9 * top) {
    throw RankDeficientError("marginalization: the blanket's information is indefinite",
                             null_space_variables(H, row_owner, rank_tolerance));
  }
  std::vector<Eigen::Index> kept;
  for (Eigen::Index k = 0; k < lambda.size(); ++k) {
    if (lambda(k) > rank_tolerance * top) kept.push_back(k);
  }
  R.resize(static_cast<Eigen::Index>(kept.size()), H.cols());
  r0.resize(static_cast<Eigen::Index>(kept.size()));
  for (std::size_t i = 0; i < kept.size(); ++i) {
    const double s = std::sqrt(lambda(kept[i]));
    R.row(i) = s * eig.eigenvectors().col(kept[i]).transpose();
    r0(i) = eig.eigenvectors().col(kept[i]).dot(b) / s;
  }
  return false;
}

// The same for H with rows that are exactly zero -- no residual reaches those directions, e.g. the velocities of
// window states seen only through reprojection rows: R is zero in their columns and the factorization runs on
// the others, where the plain Cholesky usually succeeds instead of failing on the first such column and falling
// back to the pivoted one (the marginalization's largest cost in the fixed-lag smoother's profile).
bool square_root(const Eigen::MatrixXd& H, const Eigen::VectorXd& b, double pivot_tolerance, double rank_tolerance,
                 const std::vector<cost::VariableId>& row_owner, Eigen::MatrixXd& R, Eigen::VectorXd& r0) {
  std::vector<Eigen::Index> informed;
  for (Eigen::Index i = 0; i < H.rows(); ++i) {
    if (!(H(i, i) == 0.0 && H.row(i).isZero(0.0))) informed.push_back(i);
  }
  const Eigen::Index k = static_cast<Eigen::Index>(informed.size());
  if (k == H.rows()) return square_root_dense(H, b, pivot_tolerance, rank_tolerance, row_owner, R, r0);
  Eigen::MatrixXd Hs(k, k);
  Eigen::VectorXd bs(k);
  std::vector<cost::VariableId> owner(k);
  for (Eigen::Index a = 0; a < k; ++a) {
    for (Eigen::Index c = 0; c < k; ++c) Hs(a, c) = H(informed[a], informed[c]);
    bs(a) = b(informed[a]);
    owner[a] = row_owner[informed[a]];
  }
  Eigen::MatrixXd Rs;
  const bool exact = k > 0 && square_root_dense(Hs, bs, pivot_tolerance, rank_tolerance, owner, Rs, r0);
  if (k == 0) {
    R.resize(0, H.cols());
    r0.resize(0);
    return true;
  }
  R.setZero(Rs.rows(), H.cols());
  for (Eigen::Index a = 0; a < k; ++a) R.col(informed[a]) = Rs.col(a);
  return exact;
}

}  // namespace

MarginalizationResult Solver::marginalize(cost::Problem& problem, const std::vector<cost::VariableId>& ids,
                                          const MarginalizationOptions& opts) {
  const std::set<cost::VariableId> M(ids.begin(), ids.end());
  if (M.size() != ids.size()) throw std::invalid_argument("marginalize: a variable id is listed twice");
  for (cost::VariableId id : ids) problem.variable(id);  // throws for unknown ids

  MarginalizationResult result;
  result.marginalized = ids;
  result.removed_residuals = problem.residuals_touching(ids);
  const Ordering o = make_ordering(
      problem, result.removed_residuals,
      [&](const cost::Variable& v) { return M.count(v.id) ? (v.fixed ? -1 : 1) : 0; },
      [&](const cost::Variable& v) { return M.count(v.id) != 0; });
  int dK = 0;
  for (std::size_t i = 0; i < o.reduced.size(); ++i) {
    if (M.count(o.reduced[i])) break;
    result.blanket.push_back(o.reduced[i]);
    result.blanket_offsets.push_back(o.reduced_offset[i]);
    dK += o.reduced_dim[i];
  }

  step_factor_valid_ = false;
  equations_.reset(problem, o, /*dense=*/true);
  equations_.accumulate(problem, o, linearizer_, &active_, /*want_cost=*/false);
  result.inactive_residuals = static_cast<int>(result.removed_residuals.size() - active_.size());
  if (opts.regularization > 0.0) equations_.add_identity(o, ids, opts.regularization);
  equations_.schur_eliminate_landmarks(o, options_.rank_tolerance);
  const Eigen::MatrixXd H = equations_.reduced_H_full();
  const Eigen::VectorXd& b = equations_.reduced_b();
  const int dM = o.reduced_size - dK;
  const std::vector<cost::VariableId> owner = o.reduced_row_owner();
  if (dM > 0) {
    Eigen::LLT<Eigen::MatrixXd, Eigen::Upper> llt;
    const Eigen::MatrixXd H_MM = H.bottomRightCorner(dM, dM);
    checked_llt(H_MM, std::vector<cost::VariableId>(owner.begin() + dK, owner.end()), options_.rank_tolerance,
                "marginalization: the marginalized variables' information H_MM", llt);
    const Eigen::MatrixXd X = llt.solve(H.bottomLeftCorner(dM, dK));  // H_MM^{-1} H_MK
    result.information = H.topLeftCorner(dK, dK) - H.topRightCorner(dK, dM) * X;
    result.gradient = b.head(dK) - X.transpose() * b.tail(dM);
  } else {
    result.information = H.topLeftCorner(dK, dK);
    result.gradient = b.head(dK);
  }
  result.information = 0.5 * (result.information + result.information.transpose()).eval();

  bool square_root_exact = false;
  const std::vector<cost::VariableId> owner_K(owner.begin(), owner.begin() + dK);
  const double pivot_tolerance = options_.rank_tolerance, prior_rank_tolerance = opts.prior_rank_tolerance;
  if (dK > 0 && !opts.defer_square_root) {
    square_root_exact = square_root(result.information, result.gradient, options_.rank_tolerance, opts.prior_rank_tolerance,
                std::vector<cost::VariableId>(owner.begin(), owner.begin() + dK), result.sqrt_information,
                result.r0);
  }
  result.rank = opts.defer_square_root ? -1 : static_cast<int>(result.sqrt_information.rows());

  // Linearization point x_K*: the first estimate where one exists (the prior's Jacobian R then stays the one
  // every other residual uses for that variable), the current value otherwise; r0 moves with it to first order.
  std::vector<cost::VariableKind> kinds;
  std::vector<std::vector<double>> x_star;
  Eigen::VectorXd r0 = result.r0;
  Eigen::VectorXd shift = Eigen::VectorXd::Zero(dK);  // deferred: x_K* [-] first estimate, where one exists
  for (std::size_t k = 0; k < result.blanket.size(); ++k) {
    const cost::Variable& v = problem.variable(result.blanket[k]);
    kinds.push_back(v.kind);
    if (v.has_first_estimate) {
      x_star.emplace_back(v.first_estimate.begin(), v.first_estimate.begin() + v.storage());
      double d[cost::kMaxTangentDim];
      cost::storage_minus(v.kind, v.chart, v.value.data(), v.first_estimate.data(), d);
      shift.segment(result.blanket_offsets[k], v.tangent()) = Eigen::Map<const Eigen::VectorXd>(d, v.tangent());
      if (result.rank > 0) {
        r0 -= result.sqrt_information.middleCols(result.blanket_offsets[k], v.tangent()) *
              Eigen::Map<const Eigen::VectorXd>(d, v.tangent());
      }
    } else {
      x_star.emplace_back(v.value.begin(), v.value.begin() + v.storage());
      if (opts.first_estimate_jacobians) problem.set_first_estimate(v.id, v.value.data());
    }
  }

  for (cost::ResidualId rid : result.removed_residuals) problem.remove_residual(rid);
  for (cost::VariableId id : ids) problem.remove_variable(id);
  if (opts.defer_square_root) {
    // Any nonzero information has rank >= 1 in every branch of square_root(); an all-zero one leaves no prior.
    if (dK > 0 && !result.information.isZero(0.0)) {
      auto prior = cost::LinearPriorResidual::deferred(
          std::move(kinds), std::move(x_star), result.information, result.gradient, std::move(shift),
          [owner_K, pivot_tolerance, prior_rank_tolerance](const Eigen::MatrixXd& H, const Eigen::VectorXd& b,
                                                          Eigen::MatrixXd& R, Eigen::VectorXd& r) {
            square_root(H, b, pivot_tolerance, prior_rank_tolerance, owner_K, R, r);
          });
      prior->set_fixed_jacobian(opts.fixed_prior_jacobian);
      result.prior = problem.add_residual(std::move(prior), result.blanket);
    }
  } else if (result.rank > 0) {
    // R^T R is H' (to round-off and the dropped pivots), so the prior need not multiply it out again.
    Eigen::MatrixXd information;
    if (square_root_exact) information = result.information;
    auto prior = std::make_unique<cost::LinearPriorResidual>(std::move(kinds), std::move(x_star),
                                                             result.sqrt_information, r0, std::move(information));
    prior->set_fixed_jacobian(opts.fixed_prior_jacobian);
    result.prior = problem.add_residual(std::move(prior), result.blanket);
  }
  return result;
}

}  // namespace slamlens::solve
