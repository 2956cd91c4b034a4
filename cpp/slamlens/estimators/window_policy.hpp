#pragma once
// The pure decisions of the marginalization policies: which window entries leave, which frame is a keyframe.
// Kept apart from the engine so that each rule is a few lines that can be read against the paper.
#include <cstddef>
#include <vector>

namespace slamlens::estimators {

// P1 Alg. 2 line 12 (MSCKF): once the clones reach N_max, the clones i with i mod 3 == 2 (1-based, oldest first)
// are dropped -- every third clone starting from the second oldest, never the newest. Returns 0-based indices.
std::vector<std::size_t> msckf_clones_to_drop(std::size_t num_clones, std::size_t max_clones);

// OpenVINS's MSCKF (Geneva et al. 2020): the clones slide -- once more than max_clones are held (the newest
// included), the oldest is dropped after this frame's update, so one leaves per frame. Returns 0-based indices.
std::vector<std::size_t> sliding_clones_to_drop(std::size_t num_clones, std::size_t max_clones);

// OKVIS keyframe test (Leutenegger et al. 2015, Sec. IV-D, simplified to landmark counts): a frame becomes a
// keyframe when the fraction of its landmarks also seen by some current keyframe is below `overlap_threshold`.
bool is_new_keyframe(std::size_t landmarks_in_frame, std::size_t landmarks_shared_with_keyframes,
                     double overlap_threshold = 0.5);

}  // namespace slamlens::estimators
