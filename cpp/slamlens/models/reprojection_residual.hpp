#pragma once
// Reprojection residuals: 2 rows (u, v) per observing camera of one body pose (mono 2, stereo 4: left u v,
// right u v; up to kMaxCameras), whitened by 1 / sigma_px.
//
// The landmark enters as a homogeneous world point h = (w, rho) so that both parameterizations share one path:
//   WorldPoint:            variables (body, Point3 p_W);              h = (p_W, 1)
//   InverseDepth:          variables (body, anchor body, InverseDepth) with f = (alpha, beta, 1) in the anchor
//                          camera A:  h = (R_a (R_BA f + rho p_BA) + rho p_a, rho)       (P2 eq. 42)
//   InverseDepthAnchorBody: variables (InverseDepth) only, observed from the anchor body itself (e.g. by the
//                          other camera of the rig); the body pose cancels, so it is not a variable.
// For each observing camera C (extrinsics T_BC applied inside):
//   q = R_BC^T (R_i^T (w - rho p_i) - rho p_BC) = rho p_C,  r = (pi(q) - z) / sigma,
// pi being Camera::project, which is invariant to the positive scale rho (rho -> 0 is a point at infinity).
// Jacobians w.r.t. the body pose (NavState: v columns are zero; or Pose) are those of P2 eq. 42, converted to
// the chart each pose variable uses. evaluate() returns false when the point is behind a camera or rho < 0.
#include <array>
#include <optional>

#include "slamlens/cost/residual_block.hpp"
#include "slamlens/manifold/pose.hpp"
#include "slamlens/models/camera.hpp"

namespace slamlens::models {

enum class LandmarkModel { WorldPoint, InverseDepth, InverseDepthAnchorBody };

LandmarkModel parse_landmark_model(const std::string& name);  // "world_point", "inverse_depth", "inverse_depth_anchor_body"

struct CameraObservation {
  models::Camera camera;
  manifold::Pose T_BC;  // camera to body
  Vec2 uv = Vec2::Zero();
};

class ReprojectionResidual final : public cost::ResidualBlock {
 public:
  static constexpr int kMaxObservations = kMaxCameras;

  // One to kMaxObservations observations of the landmark (one per camera) from the same body pose. body_kind is NavState or
  // Pose; anchor_kind likewise (default: body_kind; an MSCKF's current NavState sees landmarks anchored in
  // pose-only clones); T_B_anchor is the anchor camera's extrinsics (ignored for WorldPoint).
  ReprojectionResidual(LandmarkModel model, cost::VariableKind body_kind, const CameraObservation* observations,
                       int num_observations, double sigma_px, const manifold::Pose& T_B_anchor = {},
                       std::optional<cost::VariableKind> anchor_kind = std::nullopt);

  int residual_dim() const override { return 2 * num_observations_; }
  int num_variables() const override;
  cost::VariableKind variable_kind(int k) const override;

  bool evaluate(const double* const* values, const manifold::ChartKind* charts, double* residual,
                double* const* jacobians) const override;

  bool uses_velocity(int) const override { return false; }  // a camera sees the pose only

  LandmarkModel model() const { return model_; }

 private:
  LandmarkModel model_;
  cost::VariableKind body_kind_;
  cost::VariableKind anchor_kind_;
  std::array<CameraObservation, kMaxObservations> observations_;
  int num_observations_;
  double inv_sigma_;
  manifold::Pose T_B_anchor_;
};

}  // namespace slamlens::models
