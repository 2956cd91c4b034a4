#pragma once
// The linear prior a marginalization step leaves on the Markov blanket x_K (P1 Alg. 4, Thm 4.2, App. B4):
//     r(x_K) = R (x_K [-] x_K*) + r0,
// R (m x dim K) the square-root information, r0 (m) the whitened residual at x_K*, both stacked in the order of
// the block's variables. With one variable and r0 = 0 it is the nonlinear prior S (x [-] mean) of every kind
// (make_prior), so both share this one block. Jacobian of variable k: R_k D_k, with D_k = d(x_k [-] x_k*)
// (storage_minus_jacobian), the identity at x_k = x_k* -- which is what first-estimate Jacobians evaluate.
//
// A marginalization prior can be large and dense (its blanket holds landmarks: R ~ 450 x 450). Its normal-equation
// terms need no Jacobian: J^T J = D^T (R^T R) D and J^T r = D^T R^T r with D = diag(D_k), so the block keeps the
// information Lambda = R^T R, computed once, and the solver forms D_a^T Lambda_ac D_c block by block
// (solve/prior_normal_equations.cpp) -- O(dim K^2) per linearization instead of O(rows x dim K^2).
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "slamlens/cost/residual_block.hpp"

namespace slamlens::cost {

class LinearPriorResidual final : public ResidualBlock {
 public:
  // kinds[k] and linearization_point[k] (storage of x_k*) for each variable; R has sum tangent_dim columns.
  // `information`, if given (non-empty), is R^T R as the caller already knows it (a marginalization's H' when R
  // is its Cholesky factor); otherwise it is computed here.
  LinearPriorResidual(std::vector<VariableKind> kinds, std::vector<std::vector<double>> linearization_point,
                      Eigen::MatrixXd R, Eigen::VectorXd r0, Eigen::MatrixXd information = {});

  int residual_dim() const override { return static_cast<int>(R_.rows()); }
  int num_variables() const override { return static_cast<int>(kinds_.size()); }
  VariableKind variable_kind(int k) const override { return kinds_[k]; }
  bool evaluate(const double* const* values, const manifold::ChartKind* charts, double* residual,
                double* const* jacobians) const override;

  const Eigen::MatrixXd& sqrt_information() const { return R_; }
  const Eigen::VectorXd& r0() const { return r0_; }
  const std::vector<std::vector<double>>& linearization_point() const { return x_star_; }
  int column_offset(int k) const { return offsets_[k]; }
  // Lambda = R^T R (dim K x dim K, symmetric, both triangles stored).
  const Eigen::MatrixXd& information() const { return information_; }
  // delta = x [-] x* stacked over the variables (values[k], charts[k]); delta has dim K entries.
  void minus(const double* const* values, const manifold::ChartKind* charts, double* delta) const;
  // D_k = d(x_k [-] x_k*)/dx_k at x_k (tangent_dim x tangent_dim, column-major); returns false, leaving `D`
  // unwritten, when D_k is the identity (vector kinds, or x_k == x_k*), so that callers can skip the product.
  bool chart_jacobian(int k, const double* value, manifold::ChartKind chart, double* D) const;

 private:
  std::vector<VariableKind> kinds_;
  std::vector<std::vector<double>> x_star_;
  Eigen::MatrixXd R_;
  Eigen::VectorXd r0_;
  std::vector<int> offsets_;
  Eigen::MatrixXd information_;
  // Scratch for evaluate(): x [-] x* stacked, and one D_k (<= 9 x 9). evaluate() is const and the solver is
  // single-threaded per problem, so these are reused without allocation.
  mutable Eigen::VectorXd delta_;
  mutable double D_[81];
};

// Nonlinear prior r = S (x [-] mean) on one variable of any kind; S is m x tangent_dim(kind).
std::unique_ptr<LinearPriorResidual> make_prior(VariableKind kind, const double* mean, const Eigen::MatrixXd& S);

}  // namespace slamlens::cost
