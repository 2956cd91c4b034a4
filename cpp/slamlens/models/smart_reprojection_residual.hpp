#pragma once
// Smart reprojection residual: one landmark seen from m body states, the landmark *not* a variable (the smart
// factors of Forster et al. 2017, used by P2's "RI-FLS smart"). Every evaluation
//   1. triangulates the point l* from the current body states (triangulation.hpp: linear, then Gauss-Newton on
//      the pixel error with the poses fixed, so l* minimizes the stacked residual over l);
//   2. stacks the whitened world-point reprojection residuals r (2 rows per camera, mono or stereo per state;
//      ReprojectionResidual does the per-view math) with their Jacobians H_x (body charts) and H_l (point);
//   3. returns N^T r and N^T H_x, N (rows x rows-3) an orthonormal basis of the left null space of H_l.
// Step 3 is the MSCKF's null-space projection, which P1 Thm 5.5 shows equal to marginalizing the landmark:
// N N^T = I - H_l (H_l^T H_l)^{-1} H_l^T, so (N^T H_x)^T (N^T H_x) and (N^T H_x)^T N^T r are the Schur complement
// of the landmark in the normal equations of (x, l) at (x*, l*). A Gauss-Newton step on the smart residuals is
// therefore the step on the landmark-as-variable cost started at the triangulated points, and marginalizing a
// state that a smart residual touches marginalizes the landmark with it. Since H_l^T r = 0 at l*, r lies in the
// range of N: ||N^T r||^2 = min_l ||r(x, l)||^2 (the profile cost), and 2 (N^T H_x)^T N^T r is its exact gradient.
// N is built from three Householder reflections of H_l (its basis is one choice; nothing downstream depends on it).
//
// evaluate() returns false -- the block contributes nothing to that linearization -- when the triangulation
// fails its gate (degenerate or low-parallax views, a point behind a camera or out of the depth range).
// With first-estimate Jacobians (two evaluations at different values) r and the Jacobians use different bases N;
// smart residuals are meant to be relinearized, as the FLS presets do.
#include <array>
#include <vector>

#include <Eigen/Core>

#include "slamlens/cost/residual_block.hpp"
#include "slamlens/models/reprojection_residual.hpp"
#include "slamlens/models/triangulation.hpp"

namespace slamlens::models {

// The landmark's observations from one body state: the left and/or right camera (1 or 2 entries).
struct SmartView {
  std::array<CameraObservation, ReprojectionResidual::kMaxObservations> cameras;
  int num_cameras = 1;
};

class SmartReprojectionResidual final : public cost::ResidualBlock {
 public:
  // One view per body variable (NavState or Pose), in variable order; at least 4 rows (two mono views or one
  // stereo view). `gate` is the triangulation gate applied at every evaluation.
  SmartReprojectionResidual(cost::VariableKind body_kind, std::vector<SmartView> views, double sigma_px,
                            const TriangulationGate& gate);

  int residual_dim() const override { return rows_ - 3; }
  int num_variables() const override { return static_cast<int>(views_.size()); }
  cost::VariableKind variable_kind(int) const override { return body_kind_; }

  bool evaluate(const double* const* values, const manifold::ChartKind* charts, double* residual,
                double* const* jacobians) const override;

  // Step 1 alone: the point triangulated from the body states `values` (world frame), with its status; with
  // the block's gate, or another one (e.g. the stricter gate a new track must pass).
  TriangulationResult triangulate_point(const double* const* values) const { return triangulate_point(values, gate_); }
  TriangulationResult triangulate_point(const double* const* values, const TriangulationGate& gate) const;
  // The whitened reprojection residual of view k (2 rows per camera) at a given world point; false if the point
  // does not project. For gating one view at the triangulated point.
  bool view_residual(const double* const* values, int k, const Vec3& p_W, double* residual) const;
  int view_rows(int k) const { return 2 * views_[k].num_cameras; }
  int stacked_rows() const { return rows_; }

 private:
  cost::VariableKind body_kind_;
  std::vector<SmartView> views_;
  std::vector<ReprojectionResidual> view_blocks_;  // world-point reprojection of each view
  TriangulationGate gate_;
  int rows_ = 0;
  int tangent_ = 0;
  // The inputs of the last evaluation: called again at the same values (an LM step's trial cost, then the next
  // linearization there), evaluate() reuses stacked_ -- the same output, without re-triangulating.
  // same_as_last() says whether the inputs equal the last ones, and records them.
  bool same_as_last(const double* const* values, const manifold::ChartKind* charts) const;
  // Steps 1-3 into stacked_ (rows 3.. of its H_x and r columns are N^T H_x, N^T r); false if inactive.
  bool project_on_null_space(const double* const* values, const manifold::ChartKind* charts) const;
  mutable std::vector<double> last_values_;
  mutable std::vector<manifold::ChartKind> last_charts_;
  mutable int last_result_ = -1;  // -1 none yet, 0 inactive, 1 stacked_ holds the projected system
  // Buffers reused by every evaluation (sized in the constructor): [H_l | H_x | r] and its Householder workspace.
  mutable std::vector<TriangulationView> triangulation_views_;
  mutable std::vector<Vec3> triangulation_rays_;
  mutable Eigen::MatrixXd stacked_;
  mutable Eigen::VectorXd workspace_;
  static constexpr int kMaxViewRows = 2 * ReprojectionResidual::kMaxObservations;
  mutable std::array<double, kMaxViewRows> view_residual_;
  mutable std::array<double, kMaxViewRows * 9> view_jacobian_body_;  // column-major, view_rows x tangent
  mutable std::array<double, kMaxViewRows * 3> view_jacobian_point_;
};

}  // namespace slamlens::models
