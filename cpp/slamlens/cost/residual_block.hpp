#pragma once
// The interface every residual of the running cost implements (IMU, reprojection, priors, P1's 2-D models).
//
// A block touches an ordered list of variables. evaluate() reads each variable's storage (layout in
// variable_kind.hpp) and chart, and writes the *whitened* residual (already multiplied by the square-root
// information) and, for each k with jacobians[k] != nullptr, the residual_dim() x tangent_dim(kind_k)
// column-major Jacobian with respect to variable k's chart tangent at values[k]:
//     J_k = d r(x_k [+] d) / d d  at d = 0.
// Nothing is allocated per call: the caller owns all buffers and reuses them between evaluations.
#include "slamlens/cost/variable_kind.hpp"
#include "slamlens/manifold/chart_kind.hpp"

namespace slamlens::cost {

class ResidualBlock {
 public:
  virtual ~ResidualBlock() = default;

  virtual int residual_dim() const = 0;
  virtual int num_variables() const = 0;
  virtual VariableKind variable_kind(int k) const = 0;

  // Returns false when the residual is not defined at these values (e.g. a landmark behind the camera);
  // the caller then treats the block as inactive for this linearization.
  virtual bool evaluate(const double* const* values, const manifold::ChartKind* charts, double* residual,
                        double* const* jacobians) const = 0;

  // Whether the residual depends on the velocity of NavState variable k (false for residuals that see only the
  // pose, e.g. reprojections: a NavState split into Pose + Velocity then gives them the Pose alone).
  virtual bool uses_velocity(int /*k*/) const { return true; }
};

}  // namespace slamlens::cost
