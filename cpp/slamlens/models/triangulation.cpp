#include "slamlens/models/triangulation.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace slamlens::models {

const char* to_string(TriangulationStatus s) {
  switch (s) {
    case TriangulationStatus::Ok: return "ok";
    case TriangulationStatus::TooFewViews: return "too_few_views";
    case TriangulationStatus::LowParallax: return "low_parallax";
    case TriangulationStatus::BehindCamera: return "behind_camera";
    case TriangulationStatus::DepthOutOfRange: return "depth_out_of_range";
    case TriangulationStatus::LargeReprojectionError: return "large_reprojection_error";
    case TriangulationStatus::Degenerate: return "degenerate";
  }
  return "?";
}

namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

// Largest angle between the world-frame (unit) rays of any two views: acos of the smallest cosine.
double max_parallax_deg(const std::vector<Vec3>& rays_W) {
  double smallest_cos = 1.0;
  for (std::size_t a = 0; a < rays_W.size(); ++a) {
    for (std::size_t b = a + 1; b < rays_W.size(); ++b) smallest_cos = std::min(smallest_cos, rays_W[a].dot(rays_W[b]));
  }
  return std::acos(std::clamp(smallest_cos, -1.0, 1.0)) * kRadToDeg;
}

// Sum over views of the squared pixel error, with the 3x3 Gauss-Newton system; false if a view is behind.
bool normal_equations(const std::vector<TriangulationView>& views, const Vec3& X, Mat3* H, Vec3* g, double* cost) {
  H->setZero();
  g->setZero();
  *cost = 0.0;
  for (const TriangulationView& v : views) {
    const Vec3 p_C = v.T_WC.R.transpose() * (X - v.T_WC.p);
    Vec2 uv;
    Mat23 Jh;
    if (!v.camera->project(p_C, &uv, &Jh)) return false;
    const Vec2 e = uv - v.uv;
    const Mat23 J = Jh * v.T_WC.R.transpose();
    *H += J.transpose() * J;
    *g += J.transpose() * e;
    *cost += e.squaredNorm();
  }
  return true;
}

}  // namespace

TriangulationResult triangulate(const std::vector<TriangulationView>& views, const TriangulationGate& gate) {
  return triangulate(views, gate, nullptr);
}

TriangulationResult triangulate(const std::vector<TriangulationView>& views, const TriangulationGate& gate,
                                std::vector<Vec3>* rays_buffer) {
  if (!(gate.min_depth >= 0.0 && gate.max_depth > gate.min_depth && gate.min_parallax_deg >= 0.0 &&
        gate.max_reprojection_px > 0.0 && gate.max_iterations >= 0)) {
    throw std::invalid_argument(
        "triangulate: gate needs 0 <= min_depth < max_depth, min_parallax_deg >= 0, max_reprojection_px > 0, "
        "max_iterations >= 0");
  }
  TriangulationResult result;
  if (views.size() < 2) {
    result.status = TriangulationStatus::TooFewViews;
    return result;
  }
  // Linear step: each view's ray (x, y, 1) ~ P X gives x P3 - P1 = 0, y P3 - P2 = 0; accumulate A^T A (4x4).
  Mat4 AtA = Mat4::Zero();
  std::vector<Vec3> local_rays;
  std::vector<Vec3>& rays_W = rays_buffer != nullptr ? *rays_buffer : local_rays;
  rays_W.clear();
  rays_W.reserve(views.size());
  for (const TriangulationView& v : views) {
    if (v.camera == nullptr) throw std::invalid_argument("triangulate: a view has no camera");
    Vec2 xy;
    try {
      xy = v.camera->unproject(v.uv);
    } catch (const std::exception&) {
      result.status = TriangulationStatus::Degenerate;
      return result;
    }
    rays_W.push_back((v.T_WC.R * Vec3(xy.x(), xy.y(), 1.0)).normalized());
    Eigen::Matrix<double, 3, 4> P;
    P.leftCols<3>() = v.T_WC.R.transpose();
    P.col(3) = -v.T_WC.R.transpose() * v.T_WC.p;
    const Eigen::RowVector4d r1 = xy.x() * P.row(2) - P.row(0);
    const Eigen::RowVector4d r2 = xy.y() * P.row(2) - P.row(1);
    AtA += r1.transpose() * r1 + r2.transpose() * r2;
  }
  result.parallax_deg = max_parallax_deg(rays_W);
  const Eigen::SelfAdjointEigenSolver<Mat4> eig(AtA);
  const Vec4 Xh = eig.eigenvectors().col(0);
  if (!Xh.allFinite() || std::abs(Xh(3)) < 1e-12 * Xh.head<3>().norm()) {
    result.status = TriangulationStatus::LowParallax;  // the solution is at infinity
    return result;
  }
  result.point = Xh.head<3>() / Xh(3);
  if (result.parallax_deg < gate.min_parallax_deg) {
    result.status = TriangulationStatus::LowParallax;
    return result;
  }
  for (const TriangulationView& v : views) {
    if ((v.T_WC.R.transpose() * (result.point - v.T_WC.p)).z() <= 0.0) {
      result.status = TriangulationStatus::BehindCamera;
      return result;
    }
  }

  // Gauss-Newton refinement of the pixel error.
  Mat3 H;
  Vec3 g;
  double cost;
  for (int it = 0; it < gate.max_iterations; ++it) {
    if (!normal_equations(views, result.point, &H, &g, &cost)) {
      result.status = TriangulationStatus::BehindCamera;
      return result;
    }
    const Eigen::LDLT<Mat3> ldlt(H);
    const Vec3 step = -ldlt.solve(g);
    if (ldlt.info() != Eigen::Success || !step.allFinite()) {
      result.status = TriangulationStatus::Degenerate;
      return result;
    }
    result.point += step;
    result.iterations = it + 1;
    if (step.norm() < 1e-12 * std::max(1.0, result.point.norm())) break;
  }

  for (const TriangulationView& v : views) {
    const Vec3 p_C = v.T_WC.R.transpose() * (result.point - v.T_WC.p);
    if (p_C.z() <= 0.0) {
      result.status = TriangulationStatus::BehindCamera;
      return result;
    }
    if (p_C.z() < gate.min_depth || p_C.z() > gate.max_depth) {
      result.status = TriangulationStatus::DepthOutOfRange;
      return result;
    }
    Vec2 uv;
    if (!v.camera->project(p_C, &uv)) {
      result.status = TriangulationStatus::BehindCamera;
      return result;
    }
    result.max_reprojection_px = std::max(result.max_reprojection_px, (uv - v.uv).norm());
  }
  result.status = result.max_reprojection_px > gate.max_reprojection_px ? TriangulationStatus::LargeReprojectionError
                                                                         : TriangulationStatus::Ok;
  return result;
}

TriangulationResult triangulate_stereo(const StereoRig& rig, const Vec2& uv_left, const Vec2& uv_right,
                                       const TriangulationGate& gate) {
  const std::vector<TriangulationView> views = {{&rig.left, manifold::Pose{}, uv_left},
                                                {&rig.right, rig.T_left_right(), uv_right}};
  return triangulate(views, gate);
}

void triangulate_stereo(const StereoRig& rig, const PixelRows& uv_left, const PixelRows& uv_right,
                        const TriangulationGate& gate, std::vector<TriangulationResult>* results) {
  if (uv_left.rows() != uv_right.rows()) {
    throw std::invalid_argument("triangulate_stereo: " + std::to_string(uv_left.rows()) + " left pixels but " +
                                std::to_string(uv_right.rows()) + " right pixels (one row per match)");
  }
  std::vector<TriangulationView> views = {{&rig.left, manifold::Pose{}, Vec2::Zero()},
                                          {&rig.right, rig.T_left_right(), Vec2::Zero()}};
  std::vector<Vec3> rays;
  results->resize(static_cast<std::size_t>(uv_left.rows()));
  for (Eigen::Index i = 0; i < uv_left.rows(); ++i) {
    views[0].uv = uv_left.row(i).transpose();
    views[1].uv = uv_right.row(i).transpose();
    (*results)[static_cast<std::size_t>(i)] = triangulate(views, gate, &rays);
  }
}

}  // namespace slamlens::models
