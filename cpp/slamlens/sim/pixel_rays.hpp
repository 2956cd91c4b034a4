#pragma once
// The unit ray of every pixel centre in the camera frame, and each pixel's angular size, from the camera model's
// own unproject: a scene point the renderer draws at a pixel is one Camera::project maps back to it, and no
// second distortion model exists. Computed once per camera.
#include <cstddef>
#include <vector>

#include "slamlens/models/camera.hpp"

namespace slamlens::sim {

class PixelRays {
 public:
  explicit PixelRays(const models::Camera& camera);

  int width() const { return width_; }
  int height() const { return height_; }
  // Rows are stored ``row_stride`` floats apart: the width rounded up to a multiple of kRowMultiple, the last
  // pixel's values repeated in the padding, so the renderer reads every row several pixels at a time.
  static constexpr int kRowMultiple = 8;
  int row_stride() const { return row_stride_; }
  // Component k (x, y, z) of the unit rays: a (height, row_stride) plane.
  const float* component(int k) const { return directions_.data() + k * plane_size(); }
  // (height, row_stride): the larger of the chords to the right and lower neighbours' rays (the last column and
  // row repeat their neighbour's), the pixel's footprint per metre of distance.
  const float* pixel_angle() const { return pixel_angle_.data(); }
  float max_pixel_angle() const { return max_pixel_angle_; }
  std::size_t plane_size() const { return static_cast<std::size_t>(height_) * row_stride_; }
  // Unit ray of one pixel, component k.
  float direction(int row, int col, int k) const {
    return component(k)[static_cast<std::size_t>(row) * row_stride_ + col];
  }

 private:
  int width_, height_, row_stride_;
  std::vector<float> directions_;  // three planes, x then y then z
  std::vector<float> pixel_angle_;
  float max_pixel_angle_ = 0.0f;
};

}  // namespace slamlens::sim
