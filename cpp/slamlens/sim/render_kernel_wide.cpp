// The renderer's kernel for CPUs with AVX2 (8 lanes): CMake compiles this file with -mavx2 on x86-64 (and
// without fused multiply-add, so it computes the baseline kernel's bits). Elsewhere it forwards to baseline.
#if defined(__AVX2__)

#define SLAMLENS_SIM_KERNEL wide
#include "slamlens/sim/render_kernel.hpp"

namespace slamlens::sim {

bool wide_kernel_runs() {
  static const bool runs = __builtin_cpu_supports("avx2");
  return runs;
}

}  // namespace slamlens::sim

#else

#include "slamlens/sim/render_kernels.hpp"

namespace slamlens::sim {

bool wide_kernel_runs() { return false; }

namespace wide {

void render_rows(const BoxRoom& room, const FaceTextures& faces, const PixelRays& rays, const Mat3& R_WC,
                 const Vec3& origin, const PixelRectangle* cones, int* row_boxes, const ViewOutputs& out) {
  baseline::render_rows(room, faces, rays, R_WC, origin, cones, row_boxes, out);
}

void cast_chunks(const BoxRoom& room, const Vec3& origin, const double* directions, std::size_t n, float* t,
                 std::int32_t* face) {
  baseline::cast_chunks(room, origin, directions, n, t, face);
}

}  // namespace wide

}  // namespace slamlens::sim

#endif
