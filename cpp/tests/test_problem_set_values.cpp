// Problem::set_values: the same values as set_value per variable, and refusals of ids it cannot walk.
#include <doctest/doctest.h>

#include <stdexcept>
#include <vector>

#include "slamlens/cost/problem.hpp"

using namespace slamlens;

namespace {

cost::Problem three_points() {
  cost::Problem p;
  const double zero[3] = {0.0, 0.0, 0.0};
  for (cost::VariableId id : {2, 5, 9}) {
    p.add_variable(id, cost::VariableKind::Point3, manifold::ChartKind::TraditionalGlobal, zero);
  }
  return p;
}

}  // namespace

TEST_CASE("set_values writes each id's storage in turn, skipping the variables it does not name") {
  cost::Problem p = three_points();
  p.set_values({2, 9}, {1.0, 2.0, 3.0, 7.0, 8.0, 9.0});
  CHECK(p.variable(2).value[0] == 1.0);
  CHECK(p.variable(2).value[2] == 3.0);
  CHECK(p.variable(5).value[0] == 0.0);
  CHECK(p.variable(9).value[0] == 7.0);
  CHECK(p.variable(9).value[2] == 9.0);
}

TEST_CASE("set_values refuses ids out of order, unknown ids and a wrong number of values") {
  cost::Problem p = three_points();
  CHECK_THROWS_AS(p.set_values({9, 2}, std::vector<double>(6, 1.0)), std::invalid_argument);
  CHECK_THROWS_AS(p.set_values({2, 4}, std::vector<double>(6, 1.0)), std::out_of_range);
  CHECK_THROWS_AS(p.set_values({2, 5}, std::vector<double>(5, 1.0)), std::invalid_argument);
  CHECK_THROWS_AS(p.set_values({2}, std::vector<double>(4, 1.0)), std::invalid_argument);
}
