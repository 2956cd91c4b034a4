#pragma once
// Product of charts: the tangent is the concatenation of the components' tangents, in order
// (e.g. ProductChart<NavStateChart, BiasChart> is P2's 15-dim navigation error (dtheta, dv, dp, db_g, db_a)).
#include <tuple>
#include <utility>

#include "slamlens/lie/types.hpp"

namespace slamlens::manifold {

template <class... Charts>
struct ProductChart {
  static constexpr int kDim = (Charts::kDim + ...);
  using Value = std::tuple<typename Charts::Value...>;
  using Tangent = Eigen::Matrix<double, kDim, 1>;
  std::tuple<Charts...> charts;

  Value plus(const Value& x, const Tangent& d) const { return plus_impl(x, d, std::index_sequence_for<Charts...>{}); }
  Tangent minus(const Value& a, const Value& b) const {
    Tangent d;
    minus_impl(a, b, d, std::index_sequence_for<Charts...>{});
    return d;
  }

 private:
  template <std::size_t I>
  static constexpr int offset() {
    constexpr int dims[] = {Charts::kDim...};
    int o = 0;
    for (std::size_t k = 0; k < I; ++k) o += dims[k];
    return o;
  }

  template <std::size_t... I>
  Value plus_impl(const Value& x, const Tangent& d, std::index_sequence<I...>) const {
    return Value{std::get<I>(charts).plus(
        std::get<I>(x), d.template segment<std::tuple_element_t<I, std::tuple<Charts...>>::kDim>(offset<I>()))...};
  }

  template <std::size_t... I>
  void minus_impl(const Value& a, const Value& b, Tangent& d, std::index_sequence<I...>) const {
    ((d.template segment<std::tuple_element_t<I, std::tuple<Charts...>>::kDim>(offset<I>()) =
          std::get<I>(charts).minus(std::get<I>(a), std::get<I>(b))),
     ...);
  }
};

}  // namespace slamlens::manifold
