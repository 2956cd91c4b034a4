#pragma once
// The geometry of the photometric replay's scene: a room (an axis-aligned box the camera is inside) and solid
// axis-aligned clutter boxes. Face ids: the room's faces 2 * axis + side (side 0 the low face), box b's faces
// 6 + 6 * b + 2 * axis + side. Rays are intersected in float, relative to the camera centre (the bounds are
// shifted by it once per view, in double; ray_hits.hpp).
#include <vector>

#include "slamlens/lie/types.hpp"

namespace slamlens::sim {

class BoxRoom {
 public:
  // Throws std::invalid_argument when a box (the room included) has lo > hi on some axis.
  BoxRoom(const Vec3& room_lo, const Vec3& room_hi, const std::vector<Vec3>& boxes_lo,
          const std::vector<Vec3>& boxes_hi);

  int box_count() const { return static_cast<int>(boxes_lo_.size()); }
  int face_count() const { return 6 + 6 * box_count(); }
  const Vec3& room_lo() const { return room_lo_; }
  const Vec3& room_hi() const { return room_hi_; }
  const Vec3& box_lo(int b) const { return boxes_lo_[b]; }
  const Vec3& box_hi(int b) const { return boxes_hi_[b]; }
  bool contains(const Vec3& point) const;
  // Throws std::invalid_argument, naming the point, when it is outside the room.
  void check_inside(const Vec3& point) const;

 private:
  Vec3 room_lo_, room_hi_;
  std::vector<Vec3> boxes_lo_, boxes_hi_;
};

}  // namespace slamlens::sim
