#pragma once
// A periodic square texture and its mipmap chain (level l has side n / 2^l), in one block of memory; sampled
// trilinearly by mip_sampling.hpp.
#include <cstdint>
#include <vector>

namespace slamlens::sim {

class MipChain {
 public:
  static constexpr int kMaxSide = 16384;  // texel indices of the whole chain stay within int32

  // ``levels[l]`` row-major, side ``sides[l]``: powers of two, each half the one before. Throws otherwise.
  MipChain(std::vector<std::vector<float>> levels, std::vector<int> sides);

  int levels() const { return static_cast<int>(sides_.size()); }
  int size() const { return sides_[0]; }

  // Level l's texels, row-major, start at texels() + offset(l).
  const float* texels() const { return storage_.data(); }
  std::int32_t offset(int level) const { return offsets_[level]; }

 private:
  std::vector<float> storage_;
  std::vector<std::int32_t> offsets_;  // where each level starts in storage_
  std::vector<int> sides_;
};

}  // namespace slamlens::sim
