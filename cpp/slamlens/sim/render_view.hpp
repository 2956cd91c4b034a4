#pragma once
// One image of the textured box room through a camera's pixel rays: per pixel, the ray is rotated into the
// world, the nearest hit taken (room exit, then each clutter box whose view cone covers the pixel, slab test),
// the hit's level-0 texel coordinates computed on its face, and the texture sampled trilinearly at the level of
// the pixel's footprint on the surface, distance * pixel angle / cos(incidence) in texels (the major axis of the
// footprint ellipse, so slanted and far surfaces are low-passed rather than aliased). One call per image; the
// per-pixel work is render_kernel.hpp's, run by the copy compiled for the widest vectors the CPU has.
//
// Texture axes keep walls upright: a face at constant x reads (y, -z), at constant y (x, -z), floor and ceiling
// (x, y); each face reads the one periodic texture at its own offset, scale and albedo.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "slamlens/sim/box_room.hpp"
#include "slamlens/sim/mip_chain.hpp"
#include "slamlens/sim/pixel_rays.hpp"

namespace slamlens::sim {

// How a face of a BoxRoom reads the texture: its offset (texels), texels per metre and albedo.
struct FaceLook {
  float offset_s, offset_r, texels_per_m, albedo;
};

// The one periodic texture and every face's look, indexed by face id.
struct FaceTextures {
  MipChain texture;
  std::vector<FaceLook> looks;
};

struct ViewOutputs {
  float* radiance;                 // (H, W) albedo x texture, required
  float* distance = nullptr;       // (H, W) distance along each ray to its hit, optional
  std::int32_t* face = nullptr;    // (H, W) face id of each hit, optional
  bool accumulate = false;         // add the radiance to what ``radiance`` holds instead of overwriting it
};

// Pixel rows and columns [r0, r1) x [c0, c1) that hold every ray meeting a box's bounding sphere; empty (r0 ==
// r1) when none does. Tested on every 8th pixel's ray with the cone widened by 1.5 coarse pixels.
struct PixelRectangle {
  int r0 = 0, r1 = 0, c0 = 0, c1 = 0;
};
PixelRectangle view_cone_rectangle(const PixelRays& rays, const Mat3& R_WC, const Vec3& origin, const Vec3& lo,
                                   const Vec3& hi);

// Nearest hit (distance along the unit ray, face id) of each of ``n`` world rays (row-major n x 3) from
// ``origin`` inside the room. Throws std::invalid_argument when ``origin`` is outside the room.
void cast_rays(const BoxRoom& room, const Vec3& origin, const double* directions, std::size_t n, float* t,
               std::int32_t* face);

// Renders camera (R_WC, origin) into ``out``. Throws std::invalid_argument when ``faces`` does not hold one look
// per face of ``room`` or the camera centre is outside the room.
void render_view(const BoxRoom& room, const FaceTextures& faces, const PixelRays& rays, const Mat3& R_WC,
                 const Vec3& origin, const ViewOutputs& out);

}  // namespace slamlens::sim
