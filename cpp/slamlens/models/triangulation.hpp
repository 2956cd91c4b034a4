#pragma once
// Triangulation of one landmark: linear (DLT on undistorted normalized rays, Hartley & Zisserman Sec. 12.2),
// then Gauss-Newton on the pixel reprojection error of every view, then gating on ray parallax, depth and
// reprojection error. Stereo (one frame) is the two-view case with the rig's left camera as the world frame.
// The status says why a track was rejected; the point is filled whenever the linear step succeeded.
#include <vector>

#include "slamlens/manifold/pose.hpp"
#include "slamlens/models/camera.hpp"
#include "slamlens/models/stereo_rig.hpp"

namespace slamlens::models {

enum class TriangulationStatus {
  Ok,
  TooFewViews,             // fewer than two views
  LowParallax,             // the largest angle between rays is below the gate (or the point is at infinity)
  BehindCamera,            // negative depth in some view
  DepthOutOfRange,         // depth outside [min_depth, max_depth] in some view
  LargeReprojectionError,  // largest pixel error above the gate after refinement
  Degenerate,              // unprojection failed or the linear system has no finite solution
};

const char* to_string(TriangulationStatus s);

// The views have enough parallax but fit no point in front of every camera, inside the depth range and the pixel
// gate: one of them is a wrong match, or the poses they were seen from are wrong.
inline bool views_disagree(TriangulationStatus s) {
  return s == TriangulationStatus::BehindCamera || s == TriangulationStatus::DepthOutOfRange ||
         s == TriangulationStatus::LargeReprojectionError;
}

struct TriangulationGate {
  double min_parallax_deg = 1.0;
  double min_depth = 0.1;
  double max_depth = 100.0;
  double max_reprojection_px = 2.0;
  int max_iterations = 10;
};

struct TriangulationView {
  const Camera* camera = nullptr;
  manifold::Pose T_WC;  // camera to world
  Vec2 uv = Vec2::Zero();
};

struct TriangulationResult {
  TriangulationStatus status = TriangulationStatus::Degenerate;
  Vec3 point = Vec3::Zero();  // world frame (left camera frame for stereo)
  double parallax_deg = 0.0;
  double max_reprojection_px = 0.0;
  int iterations = 0;
};

TriangulationResult triangulate(const std::vector<TriangulationView>& views, const TriangulationGate& gate);
// The same, with the per-view rays kept in a caller's buffer (reused: no allocation once it has grown; nullptr:
// a local one).
TriangulationResult triangulate(const std::vector<TriangulationView>& views, const TriangulationGate& gate,
                                std::vector<Vec3>* rays_buffer);

// Left-camera-frame point of a stereo match (pixels in the left and right images).
TriangulationResult triangulate_stereo(const StereoRig& rig, const Vec2& uv_left, const Vec2& uv_right,
                                       const TriangulationGate& gate);

// Every match of one stereo frame: row i of uv_left with row i of uv_right, result i in *results (resized to
// the row count). The two views and the ray buffer are shared by all rows, so a frame allocates only *results.
using PixelRows = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;
void triangulate_stereo(const StereoRig& rig, const PixelRows& uv_left, const PixelRows& uv_right,
                        const TriangulationGate& gate, std::vector<TriangulationResult>* results);

}  // namespace slamlens::models
