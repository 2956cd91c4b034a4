#pragma once
// The two compiled copies of render_kernel.hpp: ``baseline`` (the build's own flags: SSE2, 4 lanes, on a plain
// x86-64 build) and ``wide`` (AVX2, 8 lanes, on x86-64; elsewhere it forwards to baseline), and which one runs.
// The kernels take no standard-library container: a container's out-of-line code instantiated in the AVX2
// file could be the copy the linker keeps for every file, and would then run on CPUs without AVX2.
#include <cstddef>
#include <cstdint>

#include "slamlens/sim/render_view.hpp"

namespace slamlens::sim {

namespace baseline {
// ``cones``: each box's view-cone rectangle; ``row_boxes``: room for one index per box.
void render_rows(const BoxRoom& room, const FaceTextures& faces, const PixelRays& rays, const Mat3& R_WC,
                 const Vec3& origin, const PixelRectangle* cones, int* row_boxes, const ViewOutputs& out);
void cast_chunks(const BoxRoom& room, const Vec3& origin, const double* directions, std::size_t n, float* t,
                 std::int32_t* face);
}  // namespace baseline

namespace wide {
// ``cones``: each box's view-cone rectangle; ``row_boxes``: room for one index per box.
void render_rows(const BoxRoom& room, const FaceTextures& faces, const PixelRays& rays, const Mat3& R_WC,
                 const Vec3& origin, const PixelRectangle* cones, int* row_boxes, const ViewOutputs& out);
void cast_chunks(const BoxRoom& room, const Vec3& origin, const double* directions, std::size_t n, float* t,
                 std::int32_t* face);
}  // namespace wide

// Whether the wide copy was compiled (x86-64) and this CPU runs it (AVX2).
bool wide_kernel_runs();

}  // namespace slamlens::sim
