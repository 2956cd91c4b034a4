#pragma once
// The renderer's per-pixel work (render_view.hpp), several pixels at a time (lanes.hpp): a RenderKernel's
// functions (render_kernels.hpp), included by render_kernel_baseline.cpp and render_kernel_wide.cpp.
#include <algorithm>
#include <cmath>
#include <vector>

#include "slamlens/sim/lanes.hpp"
#include "slamlens/sim/mip_sampling.hpp"
#include "slamlens/sim/ray_hits.hpp"
#include "slamlens/sim/render_kernels.hpp"

namespace slamlens::sim::SLAMLENS_SIM_KERNEL {

// Each lane's texture lookup on their hit faces: level-0 texel coordinates wrapped into [0, size), the level
// of detail, and the faces' albedo.
struct TextureLookup {
  FloatLanes s, r, lod, albedo;
};

inline TextureLookup texture_lookup(const float o[3], const FloatLanes d[3], const HitLanes& hit,
                             const FaceLook* looks, FloatLanes pixel_angle, float size) {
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

inline void render_rows(const BoxRoom& room, const FaceTextures& faces, const PixelRays& rays, const Mat3& R_WC,
                        const Vec3& origin, const PixelRectangle* cones, int* row_boxes, const ViewOutputs& out) {
  const std::vector<CentredBox> centred = centre_on(room, origin);
  const Eigen::Matrix3f R = R_WC.cast<float>();
  const float o[3] = {static_cast<float>(origin.x()), static_cast<float>(origin.y()), static_cast<float>(origin.z())};
  const float size = static_cast<float>(faces.texture.size());
  const int width = rays.width(), height = rays.height();
  IntLanes lane;
  for (int k = 0; k < kLanes; ++k) lane[k] = k;
  for (int row = 0; row < height; ++row) {
    int boxes_in_row = 0;
    for (int b = 0; b < room.box_count(); ++b) {
      if (cones[b].r0 <= row && row < cones[b].r1) row_boxes[boxes_in_row++] = b;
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
      for (int i = 0; i < boxes_in_row; ++i) {
        const int b = row_boxes[i];
        if (cones[b].c1 <= col || cones[b].c0 >= col + kLanes) continue;
        if (!inverted) {
          for (int k = 0; k < 3; ++k) inv_d[k] = 1.0f / d[k];
          inverted = true;
        }
        const IntLanes columns = lane + col;
        enter_box(centred[1 + b], b, d, inv_d, (columns >= cones[b].c0) & (columns < cones[b].c1), &hit);
      }
      const TextureLookup at = texture_lookup(o, d, hit, faces.looks.data(), load_lanes(rays.pixel_angle() + in), size);
      const FloatLanes value = trilinear(faces.texture, at.s, at.r, at.lod) * at.albedo;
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

// A chunk of rays at a time; the last chunk repeats the last ray.
void cast_chunks(const BoxRoom& room, const Vec3& origin, const double* directions, std::size_t n, float* t,
                        std::int32_t* face) {
  const std::vector<CentredBox> centred = centre_on(room, origin);
  for (std::size_t first = 0; first < n; first += kLanes) {
    FloatLanes d[3], inv_d[3];
    for (int k = 0; k < kLanes; ++k) {
      const std::size_t ray = std::min(first + k, n - 1);
      for (int axis = 0; axis < 3; ++axis) d[axis][k] = static_cast<float>(directions[3 * ray + axis]);
    }
    for (int axis = 0; axis < 3; ++axis) inv_d[axis] = 1.0f / d[axis];
    HitLanes hit = room_exit(centred[0], d);
    for (int b = 0; b < room.box_count(); ++b) enter_box(centred[1 + b], b, d, inv_d, splat(-1), &hit);
    for (std::size_t k = 0; k < static_cast<std::size_t>(kLanes) && first + k < n; ++k) {
      t[first + k] = hit.t[k];
      face[first + k] = hit.face[k];
    }
  }
}

}  // namespace slamlens::sim::SLAMLENS_SIM_KERNEL
