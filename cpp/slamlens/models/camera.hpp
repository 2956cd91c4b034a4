#pragma once
// Camera models: pinhole projection with radial-tangential (EuRoC, OpenCV's k1 k2 p1 p2) or
// equidistant (Kannala-Brandt k1..k4, Kalibr's "equidistant") distortion, or none.
// project() gives pixels and the 2x3 Jacobian w.r.t. the point in the camera frame;
// unproject() inverts the distortion iteratively (Gauss-Newton on the 2x2 distortion map).
#include <string>

#include "slamlens/lie/types.hpp"

namespace slamlens::models {

enum class Distortion { None, RadialTangential, Equidistant };

Distortion parse_distortion(const std::string& name);  // "none", "radial-tangential" / "radtan", "equidistant"
const char* to_string(Distortion d);

// The most cameras one body carries that the estimators handle (a landmark's views from one body pose are one
// residual with up to this many 2-row blocks); the stream format itself has no limit.
inline constexpr int kMaxCameras = 4;

class Camera {
 public:
  Camera() = default;
  Camera(double fx, double fy, double cx, double cy, Distortion distortion, const Vec4& coefficients, int width,
         int height);

  // Points closer than this along the optical axis do not project.
  static constexpr double kMinDepth = 1e-6;

  // Pixel of p_C; false (and no output) when the point is not in front of the camera.
  bool project(const Vec3& p_C, Vec2* uv, Mat23* d_uv_d_p = nullptr) const;
  // Normalized image coordinates (x, y) of a pixel: the ray is (x, y, 1). Throws if the iteration fails.
  Vec2 unproject(const Vec2& uv) const;

  // The distortion on normalized coordinates, and its 2x2 Jacobian.
  Vec2 distort(const Vec2& xy, Mat2* d_distorted_d_xy = nullptr) const;
  Vec2 undistort(const Vec2& xy_distorted) const;

  bool in_image(const Vec2& uv, double border = 0.0) const {
    return uv.x() >= border && uv.y() >= border && uv.x() <= width_ - 1 - border && uv.y() <= height_ - 1 - border;
  }

  double fx() const { return fx_; }
  double fy() const { return fy_; }
  double cx() const { return cx_; }
  double cy() const { return cy_; }
  int width() const { return width_; }
  int height() const { return height_; }
  Distortion distortion() const { return distortion_; }
  const Vec4& coefficients() const { return k_; }

 private:
  double fx_ = 1, fy_ = 1, cx_ = 0, cy_ = 0;
  Distortion distortion_ = Distortion::None;
  Vec4 k_ = Vec4::Zero();
  int width_ = 0, height_ = 0;
};

}  // namespace slamlens::models
