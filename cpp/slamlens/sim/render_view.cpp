#include "slamlens/sim/render_view.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "slamlens/sim/render_kernels.hpp"

namespace slamlens::sim {

namespace {

constexpr int kCoarse = 8;  // pixel step of the grid on which box view cones are tested

}  // namespace

PixelRectangle view_cone_rectangle(const PixelRays& rays, const Mat3& R_WC, const Vec3& origin, const Vec3& lo,
                                   const Vec3& hi) {
  const int width = rays.width(), height = rays.height();
  const Vec3 centre = 0.5 * (lo + hi);
  const double radius = 0.5 * (hi - lo).norm();
  const Vec3 to_centre = centre - origin;
  const double dist = to_centre.norm();
  if (dist <= radius * 1.05) return {0, height, 0, width};
  const Vec3 axis_C = R_WC.transpose() * (to_centre / dist);
  if (axis_C.z() < -0.99) return {};
  const double widening = static_cast<double>(rays.max_pixel_angle()) * kCoarse * 1.5;
  const double cos_cone = std::cos(std::min(M_PI, std::asin(radius / dist) + widening));
  int row_first = -1, row_last = -1, col_first = -1, col_last = -1;
  for (int i = 0, row = 0; row < height; ++i, row += kCoarse) {
    for (int j = 0, col = 0; col < width; ++j, col += kCoarse) {
      const double cosine = axis_C.x() * rays.direction(row, col, 0) + axis_C.y() * rays.direction(row, col, 1) +
                            axis_C.z() * rays.direction(row, col, 2);
      if (cosine < cos_cone) continue;
      if (row_first < 0) row_first = i;
      row_last = i;
      col_first = col_first < 0 ? j : std::min(col_first, j);
      col_last = std::max(col_last, j);
    }
  }
  if (row_first < 0) return {};
  return {std::max(0, (row_first - 1) * kCoarse), std::min(height, (row_last + 2) * kCoarse),
          std::max(0, (col_first - 1) * kCoarse), std::min(width, (col_last + 2) * kCoarse)};
}

void render_view(const BoxRoom& room, const FaceTextures& faces, const PixelRays& rays, const Mat3& R_WC,
                 const Vec3& origin, const ViewOutputs& out) {
  if (static_cast<int>(faces.looks.size()) != room.face_count()) {
    throw std::invalid_argument("the scene has " + std::to_string(room.face_count()) + " faces but " +
                                std::to_string(faces.looks.size()) + " face looks");
  }
  room.check_inside(origin);
  std::vector<PixelRectangle> cones;
  for (int b = 0; b < room.box_count(); ++b) {
    cones.push_back(view_cone_rectangle(rays, R_WC, origin, room.box_lo(b), room.box_hi(b)));
  }
  std::vector<int> row_boxes(cones.size());
  render_kernel().render_rows(room, faces, rays, R_WC, origin, cones.data(), row_boxes.data(), out);
}

void cast_rays(const BoxRoom& room, const Vec3& origin, const double* directions, std::size_t n, float* t,
               std::int32_t* face) {
  render_kernel().cast_chunks(room, origin, directions, n, t, face);
}

}  // namespace slamlens::sim
