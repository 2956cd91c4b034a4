#include "slamlens/sim/mip_chain.hpp"

#include <stdexcept>
#include <string>

namespace slamlens::sim {

MipChain::MipChain(std::vector<std::vector<float>> levels, std::vector<int> sides) : sides_(std::move(sides)) {
  if (levels.empty() || levels.size() != sides_.size()) {
    throw std::invalid_argument("a mip chain needs at least one level, and one side per level");
  }
  std::size_t total = 0;
  for (std::size_t l = 0; l < levels.size(); ++l) {
    const int side = sides_[l];
    if (side < 1 || (side & (side - 1)) != 0 || (l > 0 && 2 * side != sides_[l - 1])) {
      throw std::invalid_argument("mip level " + std::to_string(l) + " has side " + std::to_string(side) +
                                  ": levels must be square, powers of two, each half the one before");
    }
    if (levels[l].size() != static_cast<std::size_t>(side) * side) {
      throw std::invalid_argument("mip level " + std::to_string(l) + " does not hold side x side texels");
    }
    total += levels[l].size();
  }
  if (sides_[0] > kMaxSide) {
    throw std::invalid_argument("a texture side of " + std::to_string(sides_[0]) + " exceeds " +
                                std::to_string(kMaxSide) + " texels");
  }
  storage_.reserve(total);
  for (std::size_t l = 0; l < levels.size(); ++l) {
    offsets_.push_back(static_cast<std::int32_t>(storage_.size()));
    storage_.insert(storage_.end(), levels[l].begin(), levels[l].end());
  }
}

}  // namespace slamlens::sim
