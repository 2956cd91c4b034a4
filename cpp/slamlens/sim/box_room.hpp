#pragma once
// The geometry of the photometric replay's scene: a room (an axis-aligned box the camera is inside) and solid
// axis-aligned clutter boxes. Face ids: the room's faces 2 * axis + side (side 0 the low face), box b's faces
// 6 + 6 * b + 2 * axis + side. Rays are intersected in float, relative to the camera centre (the bounds are
// shifted by it once per view, in double).
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "slamlens/lie/types.hpp"
#include "slamlens/sim/lanes.hpp"

namespace slamlens::sim {

// The nearest hit of eight rays: distance along each unit ray, and the face id hit.
struct HitLanes {
  FloatLanes t;
  IntLanes face;
};

// Bounds of a box relative to the camera centre, in every lane.
struct CentredBox {
  FloatLanes lo[3], hi[3];
};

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

  // The room and every box relative to ``origin`` (room first). Throws when ``origin`` is outside the room.
  void centre_on(const Vec3& origin, std::vector<CentredBox>* centred) const;

  // Nearest hit of each of ``n`` world rays (row-major n x 3) from ``origin`` inside the room.
  void cast(const Vec3& origin, const double* directions, std::size_t n, float* t, std::int32_t* face) const;

 private:
  Vec3 room_lo_, room_hi_;
  std::vector<Vec3> boxes_lo_, boxes_hi_;
};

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

}  // namespace slamlens::sim
