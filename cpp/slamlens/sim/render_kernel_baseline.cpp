// The renderer's kernel compiled with the build's own flags (4 lanes on a plain x86-64 build).
#define SLAMLENS_SIM_KERNEL baseline
#include "slamlens/sim/render_kernel.hpp"

namespace slamlens::sim {

const RenderKernel kBaselineKernel = {"baseline", &baseline::render_rows, &baseline::cast_chunks};

}  // namespace slamlens::sim
