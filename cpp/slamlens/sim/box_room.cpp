#include "slamlens/sim/box_room.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace slamlens::sim {

namespace {

void check_box(const Vec3& lo, const Vec3& hi, const std::string& what) {
  if (!(lo.array() <= hi.array()).all()) throw std::invalid_argument(what + ": a lower corner exceeds the upper one");
}

CentredBox centred(const Vec3& lo, const Vec3& hi, const Vec3& origin) {
  CentredBox box;
  for (int axis = 0; axis < 3; ++axis) {
    box.lo[axis] = splat(static_cast<float>(lo[axis] - origin[axis]));
    box.hi[axis] = splat(static_cast<float>(hi[axis] - origin[axis]));
  }
  return box;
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

void BoxRoom::centre_on(const Vec3& origin, std::vector<CentredBox>* boxes) const {
  if (!contains(origin)) {
    throw std::invalid_argument("the camera centre (" + std::to_string(origin.x()) + ", " +
                                std::to_string(origin.y()) + ", " + std::to_string(origin.z()) +
                                ") is outside the room");
  }
  boxes->clear();
  boxes->push_back(centred(room_lo_, room_hi_, origin));
  for (int b = 0; b < box_count(); ++b) boxes->push_back(centred(boxes_lo_[b], boxes_hi_[b], origin));
}

void BoxRoom::cast(const Vec3& origin, const double* directions, std::size_t n, float* t,
                   std::int32_t* face) const {
  std::vector<CentredBox> centred;
  centre_on(origin, &centred);
  for (std::size_t first = 0; first < n; first += kLanes) {
    FloatLanes d[3], inv_d[3];
    for (int k = 0; k < kLanes; ++k) {
      const std::size_t ray = std::min(first + k, n - 1);  // the last chunk repeats the last ray
      for (int axis = 0; axis < 3; ++axis) d[axis][k] = static_cast<float>(directions[3 * ray + axis]);
    }
    for (int axis = 0; axis < 3; ++axis) inv_d[axis] = 1.0f / d[axis];
    HitLanes hit = room_exit(centred[0], d);
    for (int b = 0; b < box_count(); ++b) enter_box(centred[1 + b], b, d, inv_d, splat(-1), &hit);
    for (std::size_t k = 0; k < kLanes && first + k < n; ++k) {
      t[first + k] = hit.t[k];
      face[first + k] = hit.face[k];
    }
  }
}

}  // namespace slamlens::sim
