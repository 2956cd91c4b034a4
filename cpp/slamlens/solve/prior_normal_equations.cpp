// NormalEquations::add_prior: the normal-equation terms of a LinearPriorResidual r = R (x [-] x*) + r0 without
// forming its Jacobian J = R D, D = diag(D_k) (P1 App. B4; linear_prior.hpp). With Lambda = R^T R cached by the
// block,
//     J^T J = D^T Lambda D   (block (a, c): D_a^T Lambda_ac D_c),      J^T r = D^T (R^T r),
// times the IRLS weight rho'(||r||^2) when the residual has a robust loss -- the sums add() would make from the
// linearized block, to round-off, at O(dim K^2) instead of O(rows x dim K^2). D_k is evaluated where
// ResidualLinearizer evaluates Jacobians (the first estimate if set, else the value) and skipped where it is the
// identity (vector kinds, or at x_k*: always so with first-estimate Jacobians).
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "slamlens/solve/normal_equations.hpp"

namespace slamlens::solve {

namespace {
using Block = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, cost::kMaxTangentDim, cost::kMaxTangentDim>;
using ConstMap = Eigen::Map<const Eigen::MatrixXd>;
}  // namespace

double NormalEquations::add_prior(const cost::Problem& problem, const cost::Residual& residual,
                                  const cost::LinearPriorResidual& prior, const Ordering& o, bool want_cost) {
  const std::size_t n = residual.variables.size();
  const Eigen::MatrixXd& Lambda = prior.information();
  // A deferred prior asked for no cost keeps its square root deferred: J^T r = D^T (Lambda delta + R^T r0).
  const bool information_form = !want_cost && !prior.has_square_root() &&
                                residual.loss.kind == cost::LossFunction::Kind::Trivial;
  prior_values_.resize(n);
  prior_charts_.resize(n);
  prior_has_D_.resize(n);
  block_of_.resize(n);
  if (prior_D_.size() < n * cost::kMaxTangentDim * cost::kMaxTangentDim) {
    prior_D_.resize(n * cost::kMaxTangentDim * cost::kMaxTangentDim);
  }
  for (std::size_t k = 0; k < n; ++k) {
    const cost::Variable& v = problem.variable(residual.variables[k]);
    prior_values_[k] = v.value.data();
    prior_charts_[k] = v.chart;
    block_of_[k] = o.find(v.id);
  }
  prior_delta_.resize(Lambda.rows());
  prior.minus(prior_values_.data(), prior_charts_.data(), prior_delta_.data());
  double s = 0.0;
  if (information_form) {
    prior_g_.noalias() = Lambda * prior_delta_;
    prior_g_ += prior.gradient();
    s = 0.0 * prior_g_.sum();  // propagates a NaN/inf into the test below
  } else {
    prior_r_.noalias() = prior.sqrt_information() * prior_delta_;
    prior_r_ += prior.r0();
    s = prior_r_.squaredNorm();
  }
  double* const D0 = prior_D_.data();
  constexpr int kD = cost::kMaxTangentDim * cost::kMaxTangentDim;
  for (std::size_t k = 0; k < n; ++k) {
    prior_has_D_[k] = 0;
    if (block_of_[k] == Ordering::kNoColumn) continue;
    const cost::Variable& v = problem.variable(residual.variables[k]);
    const double* at = v.has_first_estimate ? v.first_estimate.data() : v.value.data();
    prior_has_D_[k] = prior.chart_jacobian(static_cast<int>(k), at, v.chart, D0 + kD * k);
    if (prior_has_D_[k]) {
      const int d = v.tangent();
      s += 0.0 * ConstMap(D0 + kD * k, d, d).sum();  // propagates a NaN/inf Jacobian entry into s
    }
  }
  if (!std::isfinite(s)) {
    throw std::runtime_error("residual " + std::to_string(residual.id) +
                             " has a non-finite value or Jacobian at the current values");
  }
  const double w = residual.loss.kind == cost::LossFunction::Kind::Trivial ? 1.0 : residual.loss.weight(s);
  if (!information_form) prior_g_.noalias() = prior.sqrt_information().transpose() * prior_r_;
  if (w != 1.0) prior_g_ *= w;

  auto dim = [&](std::size_t k) { return cost::tangent_dim(prior.variable_kind(static_cast<int>(k))); };
  auto D = [&](std::size_t k) { return ConstMap(D0 + kD * k, dim(k), dim(k)); };
  // out = w D_a^T Lambda_ac D_c.
  Block out, tmp;
  auto pair_block = [&](std::size_t a, std::size_t c) -> const Block& {
    out = Lambda.block(prior.column_offset(static_cast<int>(a)), prior.column_offset(static_cast<int>(c)), dim(a),
                       dim(c));
    if (prior_has_D_[c]) {
      tmp = out.lazyProduct(D(c));
      out = tmp;
    }
    if (prior_has_D_[a]) {
      tmp = D(a).transpose().lazyProduct(out);
      out = tmp;
    }
    if (w != 1.0) out *= w;
    return out;
  };

  for (std::size_t a = 0; a < n; ++a) {
    const int sa = block_of_[a];
    if (sa == Ordering::kNoColumn) continue;
    const int da = dim(a);
    Eigen::Matrix<double, Eigen::Dynamic, 1, 0, cost::kMaxTangentDim, 1> g =
        prior_g_.segment(prior.column_offset(static_cast<int>(a)), da);
    if (prior_has_D_[a]) g = D(a).transpose() * prior_g_.segment(prior.column_offset(static_cast<int>(a)), da);
    if (sa < 0) {
      const int l = -sa - 1;
      H_ll_[l] += pair_block(a, a);
      b_l_[l] += g;
      continue;
    }
    b_.segment(o.reduced_offset[sa], da) += g;
    for (std::size_t c = 0; c < n; ++c) {
      const int sc = block_of_[c];
      if (sc == Ordering::kNoColumn) continue;
      if (sc < 0) {
        Eigen::Map<Eigen::MatrixXd>(coupling(-sc - 1, sa), da, 3) += pair_block(a, c);
      } else if (sa <= sc) {
        if (dense_) {
          H_.block(o.reduced_offset[sa], o.reduced_offset[sc], da, dim(c)) += pair_block(a, c);
        } else {
          add_reduced_block(sa, sc, pair_block(a, c), o);
        }
      }
    }
  }
  return information_form ? std::numeric_limits<double>::quiet_NaN() : residual.loss.rho(s);
}

}  // namespace slamlens::solve
