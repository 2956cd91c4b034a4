#include "slamlens/sim/render_view.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace slamlens::sim {

namespace {

constexpr int kCoarse = 8;  // pixel step of the grid on which box view cones are tested

// Eight pixels' texture lookup on their hit faces: level-0 texel coordinates wrapped into [0, size), the level
// of detail, and the faces' albedo.
struct TextureLookup {
  FloatLanes s, r, lod, albedo;
};

TextureLookup texture_lookup(const float o[3], const FloatLanes d[3], const HitLanes& hit,
                             const std::vector<FaceLook>& looks, FloatLanes pixel_angle, float size) {
  FloatLanes texels_per_m, offset_s, offset_r, albedo;
  IntLanes axis;
  if (all_equal(hit.face)) {  // the common case: neighbouring pixels see one face
    const FaceLook& look = looks[hit.face[0]];
    texels_per_m = splat(look.texels_per_m), offset_s = splat(look.offset_s), offset_r = splat(look.offset_r);
    albedo = splat(look.albedo);
    axis = splat((hit.face[0] % 6) / 2);
  } else {
    for (int k = 0; k < kLanes; ++k) {
      const FaceLook& look = looks[hit.face[k]];
      texels_per_m[k] = look.texels_per_m, offset_s[k] = look.offset_s, offset_r[k] = look.offset_r;
      albedo[k] = look.albedo;
      axis[k] = (hit.face[k] % 6) / 2;
    }
  }
  const FloatLanes px = o[0] + hit.t * d[0], py = o[1] + hit.t * d[1], pz = o[2] + hit.t * d[2];
  // Texture axes: a face at constant x reads (y, -z), at constant y (x, -z), floor and ceiling (x, y).
  const IntLanes on_x = axis == splat(0), on_y = axis == splat(1), on_z = axis == splat(2);
  FloatLanes s = on_x ? py : px, r = on_z ? py : -pz;
  s = s * texels_per_m + offset_s;
  r = r * texels_per_m + offset_r;
  const float inv_size = static_cast<float>(1.0 / size);
  s -= size * floor_lanes(s * inv_size);
  r -= size * floor_lanes(r * inv_size);
  const FloatLanes cos_incidence = abs_lanes(on_x ? d[0] : (on_y ? d[1] : d[2]));
  const FloatLanes footprint =
      max_lanes(hit.t * pixel_angle / max_lanes(cos_incidence, splat(0.05f)) * texels_per_m, splat(1e-6f));
  return {s, r, log2_lanes(footprint), albedo};
}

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
  std::vector<CentredBox> centred;
  room.centre_on(origin, &centred);
  std::vector<PixelRectangle> cones;
  for (int b = 0; b < room.box_count(); ++b) {
    cones.push_back(view_cone_rectangle(rays, R_WC, origin, room.box_lo(b), room.box_hi(b)));
  }
  const Eigen::Matrix3f R = R_WC.cast<float>();
  const float o[3] = {static_cast<float>(origin.x()), static_cast<float>(origin.y()), static_cast<float>(origin.z())};
  const float size = static_cast<float>(faces.texture.size());
  const int width = rays.width(), height = rays.height();
  IntLanes lane;
  for (int k = 0; k < kLanes; ++k) lane[k] = k;
  std::vector<int> row_boxes;
  row_boxes.reserve(cones.size());
  for (int row = 0; row < height; ++row) {
    row_boxes.clear();
    for (int b = 0; b < room.box_count(); ++b) {
      if (cones[b].r0 <= row && row < cones[b].r1) row_boxes.push_back(b);
    }
    for (int col = 0; col < width; col += kLanes) {
      const std::size_t in = static_cast<std::size_t>(row) * rays.row_stride() + col;
      const FloatLanes c[3] = {load_lanes(rays.component(0) + in), load_lanes(rays.component(1) + in),
                               load_lanes(rays.component(2) + in)};
      FloatLanes d[3];
      for (int k = 0; k < 3; ++k) d[k] = R(k, 0) * c[0] + R(k, 1) * c[1] + R(k, 2) * c[2];
      HitLanes hit = room_exit(centred[0], d);
      bool inverted = false;
      FloatLanes inv_d[3];
      for (const int b : row_boxes) {
        if (cones[b].c1 <= col || cones[b].c0 >= col + kLanes) continue;
        if (!inverted) {
          for (int k = 0; k < 3; ++k) inv_d[k] = 1.0f / d[k];
          inverted = true;
        }
        const IntLanes columns = lane + col;
        enter_box(centred[1 + b], b, d, inv_d, (columns >= cones[b].c0) & (columns < cones[b].c1), &hit);
      }
      const TextureLookup at = texture_lookup(o, d, hit, faces.looks, load_lanes(rays.pixel_angle() + in), size);
      const FloatLanes value = faces.texture.trilinear(at.s, at.r, at.lod) * at.albedo;
      const std::size_t at_out = static_cast<std::size_t>(row) * width + col;
      if (col + kLanes <= width) {
        store_lanes(out.radiance + at_out, out.accumulate ? load_lanes(out.radiance + at_out) + value : value);
        if (out.distance != nullptr) store_lanes(out.distance + at_out, hit.t);
        if (out.face != nullptr) store_lanes(out.face + at_out, hit.face);
        continue;
      }
      for (int k = 0; k < width - col; ++k) {  // the row's last, partial chunk
        out.radiance[at_out + k] = out.accumulate ? out.radiance[at_out + k] + value[k] : value[k];
        if (out.distance != nullptr) out.distance[at_out + k] = hit.t[k];
        if (out.face != nullptr) out.face[at_out + k] = hit.face[k];
      }
    }
  }
}

}  // namespace slamlens::sim
