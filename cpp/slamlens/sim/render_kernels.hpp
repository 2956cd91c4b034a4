#pragma once
// The compiled copies of render_kernel.hpp: ``baseline`` (the build's own flags: SSE2, 4 lanes, on a plain x86-64
// build) and, on x86-64, ``wide`` (AVX2, 8 lanes), and the one this CPU runs. The kernels take no
// standard-library container: a container's out-of-line code instantiated in the AVX2 file could be the copy the
// linker keeps for every file, and would then run on CPUs without AVX2.
#include <cstddef>
#include <cstdint>

#include "slamlens/sim/render_view.hpp"

namespace slamlens::sim {

struct RenderKernel {
  const char* name;
  // render_view of a camera centre inside the room: ``cones`` each box's view-cone rectangle, ``row_boxes`` room
  // for one index per box.
  void (*render_rows)(const BoxRoom& room, const FaceTextures& faces, const PixelRays& rays, const Mat3& R_WC,
                      const Vec3& origin, const PixelRectangle* cones, int* row_boxes, const ViewOutputs& out);
  // cast_rays from an origin inside the room.
  void (*cast_chunks)(const BoxRoom& room, const Vec3& origin, const double* directions, std::size_t n, float* t,
                      std::int32_t* face);
};

extern const RenderKernel kBaselineKernel;  // render_kernel_baseline.cpp

// The wide kernel (render_kernel_wide.cpp) where it was compiled and the CPU has AVX2, else the baseline one.
const RenderKernel& render_kernel();

}  // namespace slamlens::sim
