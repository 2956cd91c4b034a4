#pragma once
// Additive chart for vector-valued variables: Bias (b_g, b_a), Point3, inverse depth, Pose2's translation, ...
#include "slamlens/lie/types.hpp"

namespace slamlens::manifold {

template <int N>
struct VectorChart {
  static constexpr int kDim = N;
  using Value = Eigen::Matrix<double, N, 1>;
  using Tangent = Eigen::Matrix<double, N, 1>;

  Value plus(const Value& x, const Tangent& d) const { return x + d; }
  Tangent minus(const Value& a, const Value& b) const { return a - b; }
};

using BiasChart = VectorChart<6>;    // (b_g, b_a)
using Point3Chart = VectorChart<3>;  // landmark in W

}  // namespace slamlens::manifold
