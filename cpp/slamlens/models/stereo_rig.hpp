#pragma once
// A calibrated stereo pair: two cameras and their extrinsics T_BC (EuRoC's T_BS of cam0 and cam1 sensor.yaml).
#include <stdexcept>

#include "slamlens/manifold/pose.hpp"
#include "slamlens/models/camera.hpp"

namespace slamlens::models {

// Maps points of the child frame into the parent: x_parent = R x_child + p.
inline Vec3 transform(const manifold::Pose& T, const Vec3& x) { return T.R * x + T.p; }
inline manifold::Pose inverse(const manifold::Pose& T) { return {T.R.transpose(), -T.R.transpose() * T.p}; }
inline manifold::Pose compose(const manifold::Pose& A, const manifold::Pose& B) { return {A.R * B.R, A.R * B.p + A.p}; }

struct StereoRig {
  Camera left, right;
  manifold::Pose T_B_left, T_B_right;  // camera to body

  StereoRig() = default;
  StereoRig(const Camera& left_camera, const manifold::Pose& T_BC_left, const Camera& right_camera,
            const manifold::Pose& T_BC_right)
      : left(left_camera), right(right_camera), T_B_left(T_BC_left), T_B_right(T_BC_right) {
    if (baseline() <= 0.0) throw std::invalid_argument("StereoRig: the two cameras coincide (zero baseline)");
  }

  // The right camera in the left camera's frame.
  manifold::Pose T_left_right() const { return compose(inverse(T_B_left), T_B_right); }
  double baseline() const { return T_left_right().p.norm(); }
};

}  // namespace slamlens::models
