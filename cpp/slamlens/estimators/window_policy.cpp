#include "slamlens/estimators/window_policy.hpp"

namespace slamlens::estimators {

std::vector<std::size_t> msckf_clones_to_drop(std::size_t num_clones, std::size_t max_clones) {
  std::vector<std::size_t> drop;
  if (num_clones < max_clones) return drop;
  for (std::size_t i = 1; i + 1 < num_clones; i += 3) drop.push_back(i);  // 1-based 2, 5, 8, ... without the newest
  return drop;
}

std::vector<std::size_t> sliding_clones_to_drop(std::size_t num_clones, std::size_t max_clones) {
  if (num_clones <= max_clones) return {};
  return {0};
}

bool is_new_keyframe(std::size_t landmarks_in_frame, std::size_t landmarks_shared_with_keyframes,
                     double overlap_threshold) {
  if (landmarks_in_frame == 0) return false;
  return static_cast<double>(landmarks_shared_with_keyframes) <
         overlap_threshold * static_cast<double>(landmarks_in_frame);
}

}  // namespace slamlens::estimators
