#include "slamlens/models/camera.hpp"

#include <cmath>
#include <stdexcept>

namespace slamlens::models {

Distortion parse_distortion(const std::string& name) {
  if (name == "none" || name.empty()) return Distortion::None;
  if (name == "radial-tangential" || name == "radtan" || name == "plumb_bob") return Distortion::RadialTangential;
  if (name == "equidistant" || name == "fisheye") return Distortion::Equidistant;
  throw std::invalid_argument("unknown distortion model '" + name +
                              "': expected 'none', 'radial-tangential' or 'equidistant'");
}

const char* to_string(Distortion d) {
  switch (d) {
    case Distortion::None: return "none";
    case Distortion::RadialTangential: return "radial-tangential";
    case Distortion::Equidistant: return "equidistant";
  }
  return "?";
}

Camera::Camera(double fx, double fy, double cx, double cy, Distortion distortion, const Vec4& coefficients,
               int width, int height)
    : fx_(fx), fy_(fy), cx_(cx), cy_(cy), distortion_(distortion), k_(coefficients), width_(width), height_(height) {
  if (!(fx > 0 && fy > 0)) throw std::invalid_argument("camera focal lengths must be positive");
  if (width <= 0 || height <= 0) throw std::invalid_argument("camera resolution must be positive");
}

Vec2 Camera::distort(const Vec2& xy, Mat2* J) const {
  const double x = xy.x(), y = xy.y();
  switch (distortion_) {
    case Distortion::None:
      if (J) J->setIdentity();
      return xy;
    case Distortion::RadialTangential: {
      const double k1 = k_(0), k2 = k_(1), p1 = k_(2), p2 = k_(3);
      const double r2 = x * x + y * y;
      const double radial = 1.0 + k1 * r2 + k2 * r2 * r2;
      const Vec2 out(x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
                     y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y);
      if (J) {
        const double dradial_dr2 = k1 + 2.0 * k2 * r2;
        (*J)(0, 0) = radial + 2.0 * x * x * dradial_dr2 + 2.0 * p1 * y + 6.0 * p2 * x;
        (*J)(0, 1) = 2.0 * x * y * dradial_dr2 + 2.0 * p1 * x + 2.0 * p2 * y;
        (*J)(1, 0) = 2.0 * x * y * dradial_dr2 + 2.0 * p1 * x + 2.0 * p2 * y;
        (*J)(1, 1) = radial + 2.0 * y * y * dradial_dr2 + 6.0 * p1 * y + 2.0 * p2 * x;
      }
      return out;
    }
    case Distortion::Equidistant: {
      // theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8), xy_d = theta_d / r * xy.
      const double r2 = x * x + y * y;
      const double r = std::sqrt(r2);
      if (r < 1e-9) {
        if (J) J->setIdentity();  // theta_d / r -> 1 at the principal point
        return xy;
      }
      const double th = std::atan(r);
      const double t2 = th * th;
      const double poly = 1.0 + t2 * (k_(0) + t2 * (k_(1) + t2 * (k_(2) + t2 * k_(3))));
      const double thd = th * poly;
      const double s = thd / r;
      if (J) {
        const double dpoly = 1.0 + t2 * (3.0 * k_(0) + t2 * (5.0 * k_(1) + t2 * (7.0 * k_(2) + t2 * 9.0 * k_(3))));
        const double dthd_dr = dpoly / (1.0 + r2);
        const double ds_dr = (dthd_dr * r - thd) / r2;
        const Vec2 dr_dxy(x / r, y / r);
        *J = s * Mat2::Identity() + xy * (ds_dr * dr_dxy.transpose());
      }
      return s * xy;
    }
  }
  return xy;
}

Vec2 Camera::undistort(const Vec2& xy_d) const {
  if (distortion_ == Distortion::None) return xy_d;
  Vec2 xy = xy_d;
  Mat2 J;
  for (int it = 0; it < 30; ++it) {
    const Vec2 err = distort(xy, &J) - xy_d;
    if (err.squaredNorm() < 1e-24) return xy;
    xy -= J.partialPivLu().solve(err);
    if (!xy.allFinite()) break;
  }
  const Vec2 err = distort(xy) - xy_d;
  if (!xy.allFinite() || err.norm() > 1e-9) {
    throw std::runtime_error("camera undistortion did not converge (the pixel lies outside the distortion model's "
                             "invertible region)");
  }
  return xy;
}

bool Camera::project(const Vec3& p, Vec2* uv, Mat23* d_uv_d_p) const {
  if (!(p.z() > kMinDepth)) return false;
  const double iz = 1.0 / p.z();
  const Vec2 xy(p.x() * iz, p.y() * iz);
  Mat2 Jd;
  const Vec2 xd = distort(xy, d_uv_d_p ? &Jd : nullptr);
  *uv = Vec2(fx_ * xd.x() + cx_, fy_ * xd.y() + cy_);
  if (d_uv_d_p) {
    Mat23 dxy_dp;
    dxy_dp << iz, 0.0, -p.x() * iz * iz,  //
        0.0, iz, -p.y() * iz * iz;
    const Mat2 K = Vec2(fx_, fy_).asDiagonal();
    *d_uv_d_p = K * Jd * dxy_dp;
  }
  return true;
}

Vec2 Camera::unproject(const Vec2& uv) const {
  return undistort(Vec2((uv.x() - cx_) / fx_, (uv.y() - cy_) / fy_));
}

}  // namespace slamlens::models
