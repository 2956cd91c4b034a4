#include "slamlens/models/smart_reprojection_residual.hpp"

#include <Eigen/Householder>
#include <algorithm>
#include <string>
#include <stdexcept>

#include "slamlens/cost/storage.hpp"
#include "slamlens/models/stereo_rig.hpp"

namespace slamlens::models {

SmartReprojectionResidual::SmartReprojectionResidual(cost::VariableKind body_kind, std::vector<SmartView> views,
                                                     double sigma_px, const TriangulationGate& gate)
    : body_kind_(body_kind), views_(std::move(views)), gate_(gate) {
  if (body_kind != cost::VariableKind::NavState && body_kind != cost::VariableKind::Pose) {
    throw std::invalid_argument("SmartReprojectionResidual: the body variables must be NavStates or Poses");
  }
  tangent_ = cost::tangent_dim(body_kind);
  view_blocks_.reserve(views_.size());
  for (const SmartView& v : views_) {
    if (v.num_cameras < 1 || v.num_cameras > ReprojectionResidual::kMaxObservations) {
      throw std::invalid_argument("SmartReprojectionResidual: a view has 1 to " + std::to_string(ReprojectionResidual::kMaxObservations) + " cameras");
    }
    view_blocks_.emplace_back(LandmarkModel::WorldPoint, body_kind, v.cameras.data(), v.num_cameras, sigma_px);
    rows_ += 2 * v.num_cameras;
  }
  if (rows_ < 4) {
    throw std::invalid_argument("SmartReprojectionResidual: needs at least 4 rows (two mono views or one stereo view)");
  }
  const int columns = 3 + tangent_ * num_variables() + 1;
  last_values_.resize(cost::storage_dim(body_kind) * views_.size());
  last_charts_.resize(views_.size());
  triangulation_views_.resize(rows_ / 2);
  triangulation_rays_.reserve(rows_ / 2);
  stacked_.resize(rows_, columns);
  workspace_.resize(columns);
}

TriangulationResult SmartReprojectionResidual::triangulate_point(const double* const* values,
                                                                 const TriangulationGate& gate) const {
  int i = 0;
  for (std::size_t k = 0; k < views_.size(); ++k) {
    const manifold::Pose T_WB = cost::load_body_pose(body_kind_, values[k]);
    for (int c = 0; c < views_[k].num_cameras; ++c) {
      const CameraObservation& obs = views_[k].cameras[c];
      triangulation_views_[i++] = {&obs.camera, compose(T_WB, obs.T_BC), obs.uv};
    }
  }
  return triangulate(triangulation_views_, gate, &triangulation_rays_);
}

bool SmartReprojectionResidual::view_residual(const double* const* values, int k, const Vec3& p_W,
                                              double* residual) const {
  const double* block_values[2] = {values[k], p_W.data()};
  const manifold::ChartKind charts[2] = {manifold::ChartKind::TraditionalGlobal,
                                         manifold::ChartKind::TraditionalGlobal};
  return view_blocks_[k].evaluate(block_values, charts, residual, nullptr);
}

bool SmartReprojectionResidual::same_as_last(const double* const* values, const manifold::ChartKind* charts) const {
  const int n = cost::storage_dim(body_kind_);
  bool same = last_result_ >= 0;
  for (int k = 0; k < num_variables(); ++k) {
    same = same && last_charts_[k] == charts[k] && std::equal(values[k], values[k] + n, &last_values_[n * k]);
    last_charts_[k] = charts[k];
    std::copy(values[k], values[k] + n, &last_values_[n * k]);
  }
  return same;
}

bool SmartReprojectionResidual::evaluate(const double* const* values, const manifold::ChartKind* charts,
                                         double* residual, double* const* jacobians) const {
  if (!same_as_last(values, charts)) {
    last_result_ = project_on_null_space(values, charts) ? 1 : 0;
  }
  if (last_result_ == 0) return false;
  const int dim = residual_dim();
  const int last = static_cast<int>(stacked_.cols()) - 1;
  Eigen::Map<Eigen::VectorXd>(residual, dim) = stacked_.col(last).tail(dim);
  if (jacobians != nullptr) {
    for (int k = 0; k < num_variables(); ++k) {
      if (jacobians[k] == nullptr) continue;
      Eigen::Map<Eigen::MatrixXd>(jacobians[k], dim, tangent_) = stacked_.block(3, 3 + tangent_ * k, dim, tangent_);
    }
  }
  return true;
}

bool SmartReprojectionResidual::project_on_null_space(const double* const* values,
                                                      const manifold::ChartKind* charts) const {
  const TriangulationResult tri = triangulate_point(values);
  if (tri.status != TriangulationStatus::Ok) return false;

  // [H_l | H_x | r], one band of rows per view: H_x is block-diagonal over the body states.
  const int last = static_cast<int>(stacked_.cols()) - 1;
  stacked_.setZero();
  int row = 0;
  for (std::size_t k = 0; k < views_.size(); ++k) {
    const int n = view_rows(static_cast<int>(k));
    const double* block_values[2] = {values[k], tri.point.data()};
    const manifold::ChartKind block_charts[2] = {charts[k], manifold::ChartKind::TraditionalGlobal};
    double* block_jacobians[2] = {view_jacobian_body_.data(), view_jacobian_point_.data()};
    if (!view_blocks_[k].evaluate(block_values, block_charts, view_residual_.data(), block_jacobians)) return false;
    stacked_.block(row, 0, n, 3) = Eigen::Map<const Eigen::MatrixXd>(view_jacobian_point_.data(), n, 3);
    stacked_.block(row, 3 + tangent_ * static_cast<int>(k), n, tangent_) =
        Eigen::Map<const Eigen::MatrixXd>(view_jacobian_body_.data(), n, tangent_);
    stacked_.col(last).segment(row, n) = Eigen::Map<const Eigen::VectorXd>(view_residual_.data(), n);
    row += n;
  }

  // Q^T [H_l | H_x | r] with Q = H_0 H_1 H_2 the Householder reflections that triangularize H_l (as in
  // Eigen's HouseholderQR): rows 3.. of Q^T H_l vanish, so those rows of Q^T are N^T.
  for (int j = 0; j < 3; ++j) {
    const int remaining = rows_ - j;
    double tau, beta;
    stacked_.col(j).tail(remaining).makeHouseholderInPlace(tau, beta);
    stacked_(j, j) = beta;
    stacked_.bottomRightCorner(remaining, last - j)
        .applyHouseholderOnTheLeft(stacked_.col(j).tail(remaining - 1), tau, workspace_.data());
  }
  return true;
}

}  // namespace slamlens::models
