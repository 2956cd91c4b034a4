#include "slamlens/models/planar/point_observation.hpp"

#include <cmath>

namespace slamlens::models::planar {

namespace {

Mat2 rotation(double theta) {
  Mat2 R;
  R << std::cos(theta), -std::sin(theta), std::sin(theta), std::cos(theta);
  return R;
}

}  // namespace

PointObservationResidual::PointObservationResidual(const Vec2& z, const Mat2& sqrt_information,
                                                   ObservationFrame frame)
    : z_(z), S_(sqrt_information), frame_(frame) {}

Vec2 PointObservationResidual::predict(const Vec3& x, const Vec2& f) const {
  const Vec2 d = f - x.head<2>();
  return frame_ == ObservationFrame::World ? d : Vec2(rotation(x(2)).transpose() * d);
}

Vec2 PointObservationResidual::inverse(const Vec3& x, const Vec2& z) const {
  return frame_ == ObservationFrame::World ? Vec2(x.head<2>() + z) : Vec2(x.head<2>() + rotation(x(2)) * z);
}

bool PointObservationResidual::evaluate(const double* const* values, const manifold::ChartKind*, double* residual,
                                        double* const* jacobians) const {
  const Vec3 x = Eigen::Map<const Vec3>(values[0]);
  const Vec2 f = Eigen::Map<const Vec2>(values[1]);
  Eigen::Map<Vec2>{residual} = S_ * (predict(x, f) - z_);
  if (jacobians == nullptr) return true;
  Eigen::Matrix<double, 2, 3> Hx;
  Mat2 Hf;
  if (frame_ == ObservationFrame::World) {
    Hx << -Mat2::Identity(), Vec2::Zero();
    Hf.setIdentity();
  } else {
    const Mat2 Rt = rotation(x(2)).transpose();
    const Vec2 d = f - x.head<2>();
    const double c = std::cos(x(2)), s = std::sin(x(2));
    Mat2 dRt;  // d R(theta)^T / d theta
    dRt << -s, c, -c, -s;
    Hx << -Rt, dRt * d;
    Hf = Rt;
  }
  // Pose2 and Point2 charts are additive, so the tangent Jacobians are the plain ones.
  if (jacobians[0] != nullptr) Eigen::Map<Eigen::Matrix<double, 2, 3>>{jacobians[0]} = S_ * Hx;
  if (jacobians[1] != nullptr) Eigen::Map<Mat2>{jacobians[1]} = S_ * Hf;
  return true;
}

}  // namespace slamlens::models::planar
