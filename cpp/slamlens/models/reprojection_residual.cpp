#include "slamlens/models/reprojection_residual.hpp"

#include <stdexcept>
#include <string>

#include "slamlens/manifold/chart_jacobians.hpp"
#include "slamlens/cost/storage.hpp"

namespace slamlens::models {

using Mat26 = Eigen::Matrix<double, 2, 6>;
using Mat34 = Eigen::Matrix<double, 3, 4>;
using Mat43 = Eigen::Matrix<double, 4, 3>;
using Mat46 = Eigen::Matrix<double, 4, 6>;

LandmarkModel parse_landmark_model(const std::string& name) {
  if (name == "world_point") return LandmarkModel::WorldPoint;
  if (name == "inverse_depth") return LandmarkModel::InverseDepth;
  if (name == "inverse_depth_anchor_body") return LandmarkModel::InverseDepthAnchorBody;
  throw std::invalid_argument("unknown landmark model '" + name +
                              "': expected 'world_point', 'inverse_depth' or 'inverse_depth_anchor_body'");
}

namespace {

// Writes the 2 rows [row0, row0 + 2) of a pose variable's Jacobian, given it w.r.t. the global (dtheta, dp) at
// the variable's pose x. No view depends on a velocity, so a chart changes only the rotation columns
// (manifold::rotation_columns_in_chart) and a NavState's velocity columns are zero. Written column block by
// column block, not as the 2x9 by 9x9 product (a general matrix product into the Map: 11 % of an fls frame's
// instructions on a stereo replay).
void write_pose_jacobian(cost::VariableKind kind, manifold::ChartKind chart, const manifold::Pose& x,
                         const Mat26& J_global, double* out, int rows, int row0) {
  const int cols = kind == cost::VariableKind::NavState ? 9 : 6;
  Eigen::Map<Eigen::MatrixXd> J(out, rows, cols);
  J.block<2, 3>(row0, 0) = manifold::rotation_columns_in_chart<2>(chart, x.R, x.p, J_global.leftCols<3>(),
                                                                  J_global.rightCols<3>());
  if (kind == cost::VariableKind::NavState) J.block<2, 3>(row0, 3).setZero();
  J.block<2, 3>(row0, cols - 3) = J_global.rightCols<3>();
}

}  // namespace

ReprojectionResidual::ReprojectionResidual(LandmarkModel model, cost::VariableKind body_kind,
                                           const CameraObservation* observations, int num_observations,
                                           double sigma_px, const manifold::Pose& T_B_anchor,
                                           std::optional<cost::VariableKind> anchor_kind)
    : model_(model),
      body_kind_(body_kind),
      anchor_kind_(anchor_kind.value_or(body_kind)),
      num_observations_(num_observations),
      T_B_anchor_(T_B_anchor) {
  for (cost::VariableKind k : {body_kind_, anchor_kind_}) {
    if (k != cost::VariableKind::NavState && k != cost::VariableKind::Pose) {
      throw std::invalid_argument("ReprojectionResidual: the body and anchor variables must be NavStates or Poses");
    }
  }
  if (num_observations < 1 || num_observations > kMaxObservations) {
    throw std::invalid_argument("ReprojectionResidual: expected 1 to " + std::to_string(kMaxObservations) + " observations (one per camera)");
  }
  if (!(sigma_px > 0.0)) throw std::invalid_argument("ReprojectionResidual: sigma_px must be > 0");
  inv_sigma_ = 1.0 / sigma_px;
  for (int o = 0; o < num_observations; ++o) observations_[o] = observations[o];
}

int ReprojectionResidual::num_variables() const {
  switch (model_) {
    case LandmarkModel::WorldPoint: return 2;
    case LandmarkModel::InverseDepth: return 3;
    case LandmarkModel::InverseDepthAnchorBody: return 1;
  }
  return 0;
}

cost::VariableKind ReprojectionResidual::variable_kind(int k) const {
  switch (model_) {
    case LandmarkModel::WorldPoint: return k == 0 ? body_kind_ : cost::VariableKind::Point3;
    case LandmarkModel::InverseDepth:
      return k == 2 ? cost::VariableKind::InverseDepth : (k == 1 ? anchor_kind_ : body_kind_);
    case LandmarkModel::InverseDepthAnchorBody: return cost::VariableKind::InverseDepth;
  }
  return cost::VariableKind::Point3;
}

bool ReprojectionResidual::evaluate(const double* const* values, const manifold::ChartKind* charts, double* residual,
                                    double* const* jacobians) const {
  const bool has_body = model_ != LandmarkModel::InverseDepthAnchorBody;
  const manifold::Pose body = has_body ? cost::load_body_pose(body_kind_, values[0]) : manifold::Pose{};

  // Homogeneous world point h = (w, rho) and its Jacobians w.r.t. the landmark and the anchor's global chart.
  Vec3 w;
  double rho = 1.0;
  Mat43 dh_dl = Mat43::Zero();
  Mat46 dh_da = Mat46::Zero();
  int landmark_index = 1, anchor_index = -1;
  manifold::Pose anchor;
  if (model_ == LandmarkModel::WorldPoint) {
    w = Eigen::Map<const Vec3>(values[1]);
    dh_dl.topRows<3>().setIdentity();
  } else {
    landmark_index = model_ == LandmarkModel::InverseDepth ? 2 : 0;
    const double* l = values[landmark_index];
    rho = l[2];
    if (rho < 0.0) return false;
    if (model_ == LandmarkModel::InverseDepth) anchor = cost::load_body_pose(anchor_kind_, values[1]);
    const Vec3 f(l[0], l[1], 1.0);
    const Vec3 u = anchor.R * (T_B_anchor_.R * f + rho * T_B_anchor_.p);
    w = u + rho * anchor.p;
    dh_dl.block<3, 2>(0, 0) = anchor.R * T_B_anchor_.R.leftCols<2>();
    dh_dl.block<3, 1>(0, 2) = anchor.R * T_B_anchor_.p + anchor.p;
    dh_dl(3, 2) = 1.0;
    dh_da.block<3, 3>(0, 0) = -so3::hat(u);
    dh_da.block<3, 3>(0, 3) = rho * Mat3::Identity();
    if (model_ == LandmarkModel::InverseDepth) anchor_index = 1;
  }

  const int rows = residual_dim();
  for (int o = 0; o < num_observations_; ++o) {
    const CameraObservation& obs = observations_[o];
    const Mat3 R_CW = obs.T_BC.R.transpose() * body.R.transpose();
    const Vec3 q = obs.T_BC.R.transpose() * (body.R.transpose() * (w - rho * body.p) - rho * obs.T_BC.p);
    Vec2 uv;
    Mat23 Jh;
    if (!obs.camera.project(q, &uv, &Jh)) return false;
    Eigen::Map<Vec2>(residual + 2 * o) = (uv - obs.uv) * inv_sigma_;
    if (jacobians == nullptr) continue;

    const Mat23 Jq = inv_sigma_ * Jh;
    Mat34 dq_dh;
    dq_dh.leftCols<3>() = R_CW;
    dq_dh.col(3) = -obs.T_BC.R.transpose() * (body.R.transpose() * body.p + obs.T_BC.p);
    const Eigen::Matrix<double, 2, 4> Jq_h = Jq * dq_dh;
    if (jacobians[landmark_index] != nullptr) {
      Eigen::Map<Eigen::MatrixXd>(jacobians[landmark_index], rows, 3).middleRows(2 * o, 2) = Jq_h * dh_dl;
    }
    if (has_body && jacobians[0] != nullptr) {
      Mat26 J;
      J.leftCols<3>() = Jq * R_CW * so3::hat(w - rho * body.p);
      J.rightCols<3>() = -rho * Jq * R_CW;
      write_pose_jacobian(body_kind_, charts[0], body, J, jacobians[0], rows, 2 * o);
    }
    if (anchor_index >= 0 && jacobians[anchor_index] != nullptr) {
      write_pose_jacobian(anchor_kind_, charts[anchor_index], anchor, Jq_h * dh_da,
                          jacobians[anchor_index], rows, 2 * o);
    }
  }
  return true;
}

}  // namespace slamlens::models
