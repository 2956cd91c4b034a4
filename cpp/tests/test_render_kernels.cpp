// The renderer's two kernel copies (SSE2 and AVX2 lanes) write the same bits, so a seed renders the same images
// on every x86-64 CPU.
#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <vector>

#include "slamlens/sim/render_kernels.hpp"

using namespace slamlens;

namespace {

struct Scene {
  models::Camera camera{458.654, 457.296, 367.215, 248.375, models::Distortion::RadialTangential,
                        Vec4(-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05), 752, 480};
  sim::PixelRays rays{camera};
  sim::BoxRoom room{Vec3(-4, -4, 0), Vec3(4, 4, 3), {Vec3(1.5, -0.5, 0), Vec3(2.5, 1.0, 0)},
                    {Vec3(2.2, 0.4, 1.6), Vec3(3.4, 2.0, 0.9)}};
  sim::FaceTextures faces = textures(room.face_count());

  static sim::FaceTextures textures(int face_count) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<std::vector<float>> levels;
    std::vector<int> sides;
    for (int side = 256; side >= 8; side /= 2) {
      levels.emplace_back(static_cast<std::size_t>(side) * side);
      for (float& texel : levels.back()) texel = u(rng);
      sides.push_back(side);
    }
    std::vector<sim::FaceLook> looks;
    for (int f = 0; f < face_count; ++f) looks.push_back({37.0f * f, 11.0f * f, 100.0f + 20.0f * f, 0.6f + 0.03f * f});
    return {sim::MipChain(levels, sides), looks};
  }
};

}  // namespace

TEST_CASE("both render kernels write the same radiance, distance and faces") {
  const sim::RenderKernel& wide = sim::render_kernel();
  if (&wide == &sim::kBaselineKernel) {
    MESSAGE("this CPU runs only the baseline kernel");
    return;
  }
  const Scene scene;
  Mat3 R_WC;  // looking along world +x (at the boxes), image y down, then turned a little
  R_WC << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  R_WC = Eigen::AngleAxisd(0.2, Vec3::UnitZ()).toRotationMatrix() * R_WC;
  const Vec3 origin(0.2, 0.1, 1.3);
  std::vector<sim::PixelRectangle> cones;
  for (int b = 0; b < scene.room.box_count(); ++b) {
    cones.push_back(sim::view_cone_rectangle(scene.rays, R_WC, origin, scene.room.box_lo(b), scene.room.box_hi(b)));
  }
  const std::size_t n = 752 * 480;
  std::vector<float> radiance[2] = {std::vector<float>(n), std::vector<float>(n)};
  std::vector<float> distance[2] = {std::vector<float>(n), std::vector<float>(n)};
  std::vector<std::int32_t> face[2] = {std::vector<std::int32_t>(n), std::vector<std::int32_t>(n)};
  std::vector<int> row_boxes(cones.size());
  for (int k = 0; k < 2; ++k) {
    const sim::ViewOutputs out{radiance[k].data(), distance[k].data(), face[k].data()};
    (k == 0 ? sim::kBaselineKernel : wide)
        .render_rows(scene.room, scene.faces, scene.rays, R_WC, origin, cones.data(), row_boxes.data(), out);
  }
  CHECK(radiance[0] == radiance[1]);
  CHECK(distance[0] == distance[1]);
  CHECK(face[0] == face[1]);
  int box_pixels = 0;
  for (const std::int32_t f : face[0]) box_pixels += f >= 6;
  CHECK(box_pixels > 1000);  // the boxes are in view, so their slab tests ran
}
