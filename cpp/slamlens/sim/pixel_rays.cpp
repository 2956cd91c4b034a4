#include "slamlens/sim/pixel_rays.hpp"

#include <algorithm>

namespace slamlens::sim {

PixelRays::PixelRays(const models::Camera& camera)
    : width_(camera.width()),
      height_(camera.height()),
      row_stride_((camera.width() + kRowMultiple - 1) / kRowMultiple * kRowMultiple) {
  std::vector<Vec3> rays(static_cast<std::size_t>(width_) * height_);
  auto at = [&](int row, int col) -> Vec3& { return rays[static_cast<std::size_t>(row) * width_ + col]; };
  for (int row = 0; row < height_; ++row) {
    for (int col = 0; col < width_; ++col) {
      const Vec2 xy = camera.unproject(Vec2(col, row));
      at(row, col) = Vec3(xy.x(), xy.y(), 1.0).normalized();
    }
  }
  directions_.resize(3 * plane_size());
  pixel_angle_.resize(plane_size());
  for (int row = 0; row < height_; ++row) {
    for (int padded = 0; padded < row_stride_; ++padded) {
      const int col = std::min(padded, width_ - 1);
      const std::size_t i = static_cast<std::size_t>(row) * row_stride_ + padded;
      const int c = std::min(col, width_ - 2), r = std::min(row, height_ - 2);
      const double du = width_ > 1 ? (at(row, c + 1) - at(row, c)).norm() : 0.0;
      const double dv = height_ > 1 ? (at(r + 1, col) - at(r, col)).norm() : 0.0;
      for (int k = 0; k < 3; ++k) directions_[k * plane_size() + i] = static_cast<float>(at(row, col)[k]);
      pixel_angle_[i] = static_cast<float>(std::max(du, dv));
      max_pixel_angle_ = std::max(max_pixel_angle_, pixel_angle_[i]);
    }
  }
}

}  // namespace slamlens::sim
