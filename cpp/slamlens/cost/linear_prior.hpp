#pragma once
// The linear prior a marginalization step leaves on the Markov blanket x_K (P1 Alg. 4, Thm 4.2, App. B4):
//     r(x_K) = R (x_K [-] x_K*) + r0,
// R (m x dim K) the square-root information, r0 (m) the whitened residual at x_K*, both stacked in the order of
// the block's variables. With one variable and r0 = 0 it is the nonlinear prior S (x [-] mean) of every kind
// (make_prior), so both share this one block. Jacobian of variable k: R_k D_k, with D_k = d(x_k [-] x_k*)
// (storage_minus_jacobian), the identity at x_k = x_k* -- which is what first-estimate Jacobians evaluate.
// With a fixed Jacobian (set_fixed_jacobian) it is R_k everywhere: the prior is a linear factor on the tangent space
// at x_K*, as P2 eq. 18 states it and GTSAM's LinearContainerFactor keeps it. That matters for consistency: R N = 0
// at x_K* (a marginalization respects the unobservable directions N), and where the chart makes N constant (the
// right-invariant one, P2 eq. 51) R keeps N unobservable at any later estimate, while R D_k(x_k) does not.
//
// A marginalization prior can be large and dense (its blanket holds landmarks: R ~ 450 x 450). Its normal-equation
// terms need no Jacobian: J^T J = D^T (R^T R) D and J^T r = D^T R^T r with D = diag(D_k), so the block keeps the
// information Lambda = R^T R, computed once, and the solver forms D_a^T Lambda_ac D_c block by block
// (solve/prior_normal_equations.cpp) -- O(dim K^2) per linearization instead of O(rows x dim K^2).
//
// Deferred square root (LinearPriorResidual::deferred): a marginalization knows H' and b' (R^T R = H', R^T r0 = b');
// R and r0 are only needed for the residual's value -- evaluate(), residual_dim(), sqrt_information(), r0() -- while
// a Gauss-Newton step only needs J^T J = D^T H' D and J^T r = D^T (H' delta + b'). A one-step filter never asks for
// the value, so the deferred prior skips the Cholesky of H' (for the exact swf's prior over ~450 landmark
// coordinates, about a quarter of its time); when the value is asked for, R and r0 are computed exactly as the eager
// prior would have them.
#include <functional>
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

  // Computes R (rank x n) and r0 with R^T R = H, R^T r0 = b. The deferred prior's information stays H (the eager
  // one built by a marginalization takes R^T R only where H was indefinite beyond round-off and R dropped
  // eigenvalues down to -1e-9 of the largest: the two then differ by those directions).
  using SquareRoot = std::function<void(const Eigen::MatrixXd& H, const Eigen::VectorXd& b, Eigen::MatrixXd& R,
                                        Eigen::VectorXd& r0)>;
  // The prior ||R (x [-] x*) + r0||^2 given by H = R^T R (symmetric, both triangles), b = R^T (r0 + R shift) and
  // the shift (dim K; the eager prior's r0 is the square root's r0 minus R shift), R and r0 computed by
  // `square_root` when first needed (see the header comment).
  static std::unique_ptr<LinearPriorResidual> deferred(std::vector<VariableKind> kinds,
                                                       std::vector<std::vector<double>> linearization_point,
                                                       Eigen::MatrixXd information, Eigen::VectorXd gradient,
                                                       Eigen::VectorXd shift, SquareRoot square_root);

  int residual_dim() const override { return static_cast<int>(sqrt_information().rows()); }
  int num_variables() const override { return static_cast<int>(kinds_.size()); }
  VariableKind variable_kind(int k) const override { return kinds_[k]; }
  bool evaluate(const double* const* values, const manifold::ChartKind* charts, double* residual,
                double* const* jacobians) const override;

  const Eigen::MatrixXd& sqrt_information() const {
    if (square_root_) materialize();
    return R_;
  }
  const Eigen::VectorXd& r0() const {
    if (square_root_) materialize();
    return r0_;
  }
  // Whether R and r0 exist (always, unless deferred and not yet asked for).
  bool has_square_root() const { return !square_root_; }
  // R^T r0, the gradient of ||r||^2 / 2 at x* (dim K).
  const Eigen::VectorXd& gradient() const { return gradient_; }
  const std::vector<std::vector<double>>& linearization_point() const { return x_star_; }
  int column_offset(int k) const { return offsets_[k]; }
  // Lambda = R^T R (dim K x dim K, symmetric, both triangles stored).
  const Eigen::MatrixXd& information() const { return information_; }
  // delta = x [-] x* stacked over the variables (values[k], charts[k]); delta has dim K entries.
  void minus(const double* const* values, const manifold::ChartKind* charts, double* delta) const;
  // D_k = d(x_k [-] x_k*)/dx_k at x_k (tangent_dim x tangent_dim, column-major); returns false, leaving `D`
  // unwritten, when D_k is the identity (vector kinds, or x_k == x_k*), so that callers can skip the product.
  bool chart_jacobian(int k, const double* value, manifold::ChartKind chart, double* D) const;
  // The Jacobian of variable k is R_k at any value (D_k taken as the identity); the residual's value is unchanged.
  void set_fixed_jacobian(bool fixed) { fixed_jacobian_ = fixed; }
  bool fixed_jacobian() const { return fixed_jacobian_; }

 private:
  std::vector<VariableKind> kinds_;
  std::vector<std::vector<double>> x_star_;
  mutable Eigen::MatrixXd R_;
  mutable Eigen::VectorXd r0_;
  std::vector<int> offsets_;
  bool fixed_jacobian_ = false;
  Eigen::MatrixXd information_;
  Eigen::VectorXd gradient_;
  // Deferred prior, until materialize() computes R_ and r0_.
  void materialize() const;
  mutable SquareRoot square_root_;
  Eigen::VectorXd shift_;
  mutable Eigen::VectorXd square_root_gradient_;  // b given to deferred() (R^T (r0 + R shift)), until used
  // Scratch for evaluate(): x [-] x* stacked, and one D_k (<= 9 x 9). evaluate() is const and the solver is
  // single-threaded per problem, so these are reused without allocation.
  mutable Eigen::VectorXd delta_;
  mutable double D_[81];
};

// Nonlinear prior r = S (x [-] mean) on one variable of any kind; S is m x tangent_dim(kind).
std::unique_ptr<LinearPriorResidual> make_prior(VariableKind kind, const double* mean, const Eigen::MatrixXd& S);

}  // namespace slamlens::cost
