// The renderer's kernel for CPUs with AVX2 (8 lanes): CMake compiles this file with -mavx2 on x86-64 (and
// without fused multiply-adds, so it computes the baseline kernel's bits). Elsewhere only the baseline runs.
#include "slamlens/sim/render_kernels.hpp"

#if defined(__AVX2__)

#define SLAMLENS_SIM_KERNEL wide
#include "slamlens/sim/render_kernel.hpp"

namespace slamlens::sim {

namespace {
const RenderKernel kWideKernel = {"avx2", &wide::render_rows, &wide::cast_chunks};
}  // namespace

const RenderKernel& render_kernel() {
  static const bool avx2 = __builtin_cpu_supports("avx2");
  return avx2 ? kWideKernel : kBaselineKernel;
}

}  // namespace slamlens::sim

#else

namespace slamlens::sim {

const RenderKernel& render_kernel() { return kBaselineKernel; }

}  // namespace slamlens::sim

#endif
