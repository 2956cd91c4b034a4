#pragma once
// Rays against a BoxRoom, several rays at a time (lanes.hpp): the room's bounds and every box's relative to
// the camera centre, then the exit from the room and the entry into each box (slab test).
#include <limits>
#include <vector>

#include "slamlens/sim/box_room.hpp"
#include "slamlens/sim/lanes.hpp"

namespace slamlens::sim::SLAMLENS_SIM_KERNEL {

// The nearest hit of each lane's ray: distance along each unit ray, and the face id hit.
struct HitLanes {
  FloatLanes t;
  IntLanes face;
};

// Bounds of a box relative to the camera centre, in every lane.
struct CentredBox {
  FloatLanes lo[3], hi[3];
};

// The room (first) and every box relative to ``origin``. Throws when ``origin`` is outside the room.
inline std::vector<CentredBox> centre_on(const BoxRoom& room, const Vec3& origin) {
  room.check_inside(origin);
  std::vector<CentredBox> boxes;
  auto add = [&](const Vec3& lo, const Vec3& hi) {
    CentredBox box;
    for (int axis = 0; axis < 3; ++axis) {
      box.lo[axis] = splat(static_cast<float>(lo[axis] - origin[axis]));
      box.hi[axis] = splat(static_cast<float>(hi[axis] - origin[axis]));
    }
    boxes.push_back(box);
  };
  add(room.room_lo(), room.room_hi());
  for (int b = 0; b < room.box_count(); ++b) add(room.box_lo(b), room.box_hi(b));
  return boxes;
}

// Where rays d (from the camera centre, inside the room) leave the room, and through which face.
inline HitLanes room_exit(const CentredBox& room, const FloatLanes d[3]) {
  HitLanes hit;
  for (int axis = 0; axis < 3; ++axis) {
    const IntLanes up = d[axis] > splat(0.0f);
    FloatLanes t = (up ? room.hi[axis] : room.lo[axis]) / d[axis];
    t = t >= splat(0.0f) ? t : splat(std::numeric_limits<float>::infinity());
    const IntLanes face = (up & 1) + 2 * axis;
    const IntLanes closer = axis == 0 ? splat(-1) : t < hit.t;
    hit.t = closer ? t : hit.t;
    hit.face = closer ? face : hit.face;
  }
  return hit;
}

// Slab test: where the rays with per-axis inverse directions inv_d (1 / d) of the ``active`` lanes enter solid
// box ``box`` closer than ``hit``, ``hit`` becomes that entry (a ray travelling +axis enters through the low
// face, side 0). A ray lying in the plane of a box face with no component across it (0 * inf) misses the box.
inline void enter_box(const CentredBox& box, int box_index, const FloatLanes d[3], const FloatLanes inv_d[3],
                      IntLanes active, HitLanes* hit) {
  FloatLanes near{}, far{};
  IntLanes face{};
  for (int axis = 0; axis < 3; ++axis) {
    const FloatLanes t1 = box.lo[axis] * inv_d[axis], t2 = box.hi[axis] * inv_d[axis];
    const FloatLanes a = min_lanes(t1, t2), b = max_lanes(t1, t2);
    const IntLanes f = (d[axis] > splat(0.0f) ? splat(0) : splat(1)) + 2 * axis;
    const IntLanes later = axis == 0 ? splat(-1) : a > near;
    near = later ? a : near;
    face = later ? f : face;
    far = axis == 0 ? b : min_lanes(far, b);
  }
  const IntLanes enters = active & (near <= far) & (near > splat(0.0f)) & (near < hit->t);
  hit->t = enters ? near : hit->t;
  hit->face = enters ? face + (6 + 6 * box_index) : hit->face;
}

}  // namespace slamlens::sim::SLAMLENS_SIM_KERNEL
