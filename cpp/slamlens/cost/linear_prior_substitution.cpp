#include "slamlens/cost/linear_prior_substitution.hpp"

#include <algorithm>
#include <set>
#include <stdexcept>
#include <string>

namespace slamlens::cost {

std::unique_ptr<LinearPriorResidual> substitute_in_prior(const LinearPriorResidual& prior,
                                                         const std::vector<VariableId>& variables,
                                                         const std::vector<PriorVariable>& added,
                                                         const std::vector<PriorSubstitution>& substitutions,
                                                         std::vector<VariableId>* new_variables) {
  if (static_cast<int>(variables.size()) != prior.num_variables()) {
    throw std::invalid_argument("substitute_in_prior: " + std::to_string(variables.size()) +
                                " variable ids for a prior over " + std::to_string(prior.num_variables()));
  }
  // The new layout: the prior's variables, then the added ones.
  std::vector<VariableId> ids = variables;
  std::vector<VariableKind> kinds;
  std::vector<std::vector<double>> x_star = prior.linearization_point();
  std::vector<int> offsets, dims;
  for (int k = 0; k < prior.num_variables(); ++k) kinds.push_back(prior.variable_kind(k));
  for (const PriorVariable& v : added) {
    if (std::find(ids.begin(), ids.end(), v.id) != ids.end()) {
      throw std::invalid_argument("substitute_in_prior: added variable " + std::to_string(v.id) + " is in the prior");
    }
    ids.push_back(v.id);
    kinds.push_back(v.kind);
    x_star.push_back(v.linearization_point);
  }
  int n = 0;
  for (VariableKind kind : kinds) {
    offsets.push_back(n);
    dims.push_back(tangent_dim(kind));
    n += dims.back();
  }
  auto index_of = [&](VariableId id) {
    const auto it = std::find(ids.begin(), ids.end(), id);
    if (it == ids.end()) {
      throw std::invalid_argument("substitute_in_prior: variable " + std::to_string(id) +
                                  " is neither in the prior nor added");
    }
    return static_cast<int>(it - ids.begin());
  };
  std::set<VariableId> substituted;
  for (const PriorSubstitution& s : substitutions) {
    if (!substituted.insert(s.variable).second) {
      throw std::invalid_argument("substitute_in_prior: variable " + std::to_string(s.variable) + " substituted twice");
    }
    if (index_of(s.variable) >= prior.num_variables()) {
      throw std::invalid_argument("substitute_in_prior: substituted variable " + std::to_string(s.variable) +
                                  " is not in the prior");
    }
  }
  for (const PriorSubstitution& s : substitutions) {
    const int k = index_of(s.variable);
    if (static_cast<int>(s.linearization_point.size()) != storage_dim(kinds[k])) {
      throw std::invalid_argument("substitute_in_prior: new linearization point of variable " +
                                  std::to_string(s.variable) + " has the wrong size");
    }
    for (const auto& [j, A] : s.terms) {
      if (j != s.variable && substituted.count(j)) {
        throw std::invalid_argument("substitute_in_prior: variable " + std::to_string(j) +
                                    " is substituted and also a term of another substitution");
      }
      if (A.rows() != dims[k] || A.cols() != dims[index_of(j)]) {
        throw std::invalid_argument("substitute_in_prior: term of variable " + std::to_string(j) + " in the "
                                    "substitution of " + std::to_string(s.variable) + " has the wrong shape");
      }
    }
  }

  // R' = [R 0] T and Lambda' = T^T [Lambda 0; 0 0] T, one substitution at a time: they touch disjoint rows of T
  // (those of their own x_k), and no x_k is another's x_j, so the products of their corrections vanish.
  const int n_old = static_cast<int>(prior.sqrt_information().cols());
  Eigen::MatrixXd R = Eigen::MatrixXd::Zero(prior.sqrt_information().rows(), n);
  R.leftCols(n_old) = prior.sqrt_information();
  Eigen::MatrixXd L = Eigen::MatrixXd::Zero(n, n);
  L.topLeftCorner(n_old, n_old) = prior.information();
  for (const PriorSubstitution& s : substitutions) {
    const int k = index_of(s.variable), ok = offsets[k], dk = dims[k];
    const Eigen::MatrixXd Rk = R.middleCols(ok, dk);
    R.middleCols(ok, dk).setZero();
    const Eigen::MatrixXd Lk = L.middleCols(ok, dk);  // columns: Lambda T
    L.middleCols(ok, dk).setZero();
    for (const auto& [j, A] : s.terms) {
      const int c = index_of(j);
      R.middleCols(offsets[c], dims[c]).noalias() += Rk * A;
      L.middleCols(offsets[c], dims[c]).noalias() += Lk * A;
    }
    const Eigen::MatrixXd Mk = L.middleRows(ok, dk);  // rows: T^T (Lambda T)
    L.middleRows(ok, dk).setZero();
    for (const auto& [j, A] : s.terms) {
      const int c = index_of(j);
      L.middleRows(offsets[c], dims[c]).noalias() += A.transpose() * Mk;
    }
    x_star[k] = s.linearization_point;
  }
  L = 0.5 * (L + L.transpose()).eval();
  if (new_variables != nullptr) *new_variables = ids;
  auto replaced = std::make_unique<LinearPriorResidual>(std::move(kinds), std::move(x_star), std::move(R), prior.r0(),
                                                        std::move(L));
  replaced->set_fixed_jacobian(prior.fixed_jacobian());
  return replaced;
}

ResidualId substitute_in_prior(Problem& problem, ResidualId prior, const std::vector<PriorVariable>& added,
                               const std::vector<PriorSubstitution>& substitutions) {
  const Residual& r = problem.residual(prior);
  const auto* block = dynamic_cast<const LinearPriorResidual*>(r.block.get());
  if (block == nullptr) {
    throw std::invalid_argument("substitute_in_prior: residual " + std::to_string(prior) + " is not a linear prior");
  }
  std::vector<VariableId> ids;
  std::unique_ptr<LinearPriorResidual> replaced = substitute_in_prior(*block, r.variables, added, substitutions, &ids);
  problem.remove_residual(prior);
  return problem.add_residual(std::move(replaced), std::move(ids));
}

}  // namespace slamlens::cost
