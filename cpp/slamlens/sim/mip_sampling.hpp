#pragma once
// Trilinear mipmapping, several pixels at a time (lanes.hpp): bilinear within the two levels of a MipChain around
// a level of detail, blended linearly between them. Texel coordinates (s, r) are those of level 0, wrapped into
// [0, n): level-0 texel i covers [i - 0.5, i + 0.5], level l's texel j covers 2^l of them, and lookups wrap
// around the period, so any coordinate samples the texture seamlessly.
#include "slamlens/sim/lanes.hpp"
#include "slamlens/sim/mip_chain.hpp"

namespace slamlens::sim::SLAMLENS_SIM_KERNEL {

// Bilinear samples of each lane's ``level`` at level-0 texel coordinates (s, r).
inline FloatLanes bilinear(const MipChain& chain, FloatLanes s, FloatLanes r, IntLanes level) {
  // 2^-level from its exponent bits, and the level's side n 2^-level (exact: powers of two).
  const IntLanes scale_bits = (splat(127) - level) << 23;
  FloatLanes scale;
  std::memcpy(&scale, &scale_bits, sizeof scale);
  const IntLanes side = to_int(splat(static_cast<float>(chain.size())) * scale), mask = side - 1;
  const FloatLanes x = (s + 0.5f) * scale - 0.5f, y = (r + 0.5f) * scale - 0.5f;
  const FloatLanes x0 = floor_lanes(x), y0 = floor_lanes(y);
  const FloatLanes fx = x - x0, fy = y - y0;
  const IntLanes i0 = to_int(x0) & mask, i1 = (i0 + 1) & mask;
  const IntLanes j0 = to_int(y0) & mask, j1 = (j0 + 1) & mask;
  IntLanes start;
  if (all_equal(level)) {
    start = splat(chain.offset(level[0]));
  } else {
    for (int k = 0; k < kLanes; ++k) start[k] = chain.offset(level[k]);
  }
  const IntLanes row0 = start + j0 * side, row1 = start + j1 * side;
  // Texel indices out to memory, texels fetched one by one, back into lanes.
  std::int32_t index[4][kLanes];
  store_lanes(index[0], row0 + i0), store_lanes(index[1], row0 + i1);
  store_lanes(index[2], row1 + i0), store_lanes(index[3], row1 + i1);
  float texel[4][kLanes];
  for (int corner = 0; corner < 4; ++corner) {
    for (int k = 0; k < kLanes; ++k) texel[corner][k] = chain.texels()[index[corner][k]];
  }
  const FloatLanes t00 = load_lanes(texel[0]), t01 = load_lanes(texel[1]);
  const FloatLanes t10 = load_lanes(texel[2]), t11 = load_lanes(texel[3]);
  const FloatLanes top = t00 + fx * (t01 - t00), bottom = t10 + fx * (t11 - t10);
  return top + fy * (bottom - top);
}

// Trilinear samples at levels of detail ``lod`` (log2 of the footprint in level-0 texels; clamped to the chain).
inline FloatLanes trilinear(const MipChain& chain, FloatLanes s, FloatLanes r, FloatLanes lod) {
  if (chain.levels() == 1) return bilinear(chain, s, r, splat(0));
  lod = min_lanes(max_lanes(lod, splat(0.0f)), splat(static_cast<float>(chain.levels() - 1)));
  const IntLanes truncated = to_int(lod), top_base = splat(chain.levels() - 2);
  const IntLanes base = truncated < top_base ? truncated : top_base;
  const FloatLanes low = bilinear(chain, s, r, base), blend = lod - to_float(base);
  // Magnified lanes (lod clamped to 0) read level 0 alone: when all of them are, the next level is not fetched.
  if (!any_lane(blend != splat(0.0f))) return low;
  return low + blend * (bilinear(chain, s, r, base + 1) - low);
}

}  // namespace slamlens::sim::SLAMLENS_SIM_KERNEL
