#include "slamlens/sim/box_room.hpp"

#include <stdexcept>
#include <string>

namespace slamlens::sim {

namespace {

void check_box(const Vec3& lo, const Vec3& hi, const std::string& what) {
  if (!(lo.array() <= hi.array()).all()) throw std::invalid_argument(what + ": a lower corner exceeds the upper one");
}

}  // namespace

BoxRoom::BoxRoom(const Vec3& room_lo, const Vec3& room_hi, const std::vector<Vec3>& boxes_lo,
                 const std::vector<Vec3>& boxes_hi)
    : room_lo_(room_lo), room_hi_(room_hi), boxes_lo_(boxes_lo), boxes_hi_(boxes_hi) {
  check_box(room_lo, room_hi, "room");
  if (boxes_lo.size() != boxes_hi.size()) throw std::invalid_argument("give as many box lower as upper corners");
  for (std::size_t b = 0; b < boxes_lo.size(); ++b) check_box(boxes_lo[b], boxes_hi[b], "box " + std::to_string(b));
}

bool BoxRoom::contains(const Vec3& point) const {
  return (point.array() >= room_lo_.array()).all() && (point.array() <= room_hi_.array()).all();
}

void BoxRoom::check_inside(const Vec3& point) const {
  if (contains(point)) return;
  throw std::invalid_argument("the camera centre (" + std::to_string(point.x()) + ", " + std::to_string(point.y()) +
                              ", " + std::to_string(point.z()) + ") is outside the room");
}

}  // namespace slamlens::sim
