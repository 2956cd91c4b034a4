// The renderer's level of detail is lanes.hpp's polynomial log2, not libm's: within 2e-7 plus two float steps of
// the result over the footprints a pixel can have, so the mip blend moves by float rounding only.
#include <doctest/doctest.h>

#include <cmath>

#define SLAMLENS_SIM_KERNEL test_lanes
#include "slamlens/sim/lanes.hpp"

using namespace slamlens::sim::test_lanes;

TEST_CASE("the lanes' log2 agrees with std::log2") {
  double worst = 0.0;  // error over the allowance
  for (float x = 1e-6f; x < 1e5f; x *= 1.0001f) {
    const double exact = std::log2(static_cast<double>(x));
    const float magnitude = static_cast<float>(std::fabs(exact));
    const double step = std::nextafter(magnitude, 1e30f) - magnitude;
    const FloatLanes lanes = log2_lanes(splat(x));
    worst = std::max(worst, std::fabs(static_cast<double>(lanes[0]) - exact) / (2e-7 + 2.0 * step));
  }
  CHECK(worst <= 1.0);
}
