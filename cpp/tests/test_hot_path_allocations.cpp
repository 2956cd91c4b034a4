// "The hot path allocates nothing per residual": once a linearizer's buffers have grown to the largest block,
// evaluating and linearizing the engine's residuals (IMU, reprojection with either landmark model, a robust
// loss, first-estimate Jacobians) makes no heap allocation.
#include <doctest/doctest.h>

#include <memory>

#include "allocation_counter.hpp"
#include "slamlens/cost/problem.hpp"
#include "slamlens/cost/residual_linearizer.hpp"
#include "slamlens/cost/storage.hpp"
#include "slamlens/models/imu_preintegration.hpp"
#include "slamlens/models/imu_residual.hpp"
#include "slamlens/models/reprojection_residual.hpp"

using namespace slamlens;
using slamlens::testing::AllocationScope;

namespace {

constexpr int kRepeats = 200;

models::Camera euroc_like_camera() {
  return models::Camera(458.654, 457.296, 367.215, 248.375, models::Distortion::RadialTangential,
                        Vec4(-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05), 752, 480);
}

// Two NavStates 0.1 s apart with their biases, a world point and an inverse-depth landmark seen from both,
// the IMU residual between them and one reprojection residual of each kind (stereo), in the given chart.
struct Scene {
  cost::Problem problem;
  std::vector<cost::ResidualId> residuals;

  explicit Scene(manifold::ChartKind chart, bool robust) {
    const manifold::NavState x0{Mat3::Identity(), Vec3(1.0, 0.0, 0.0), Vec3::Zero()};
    models::ImuNoise noise{1.7e-4, 2e-3, 1.9e-5, 3e-3};
    models::ImuPreintegration pim(noise, Vec3::Zero(), Vec3::Zero());
    for (int i = 0; i < 20; ++i) pim.integrate(0.005, Vec3(0.01, 0.02, 0.3), Vec3(0.1, 0.0, 9.81));
    const manifold::NavState x1 = pim.predict(x0, Vec3::Zero(), Vec3::Zero());
    double s0[15], s1[15];
    cost::store_nav_state(x0, s0);
    cost::store_nav_state(x1, s1);
    const double bias[6] = {0, 0, 0, 0, 0, 0};
    problem.add_variable(0, cost::VariableKind::NavState, chart, s0);
    problem.add_variable(1, cost::VariableKind::Bias, manifold::ChartKind::TraditionalGlobal, bias);
    problem.add_variable(2, cost::VariableKind::NavState, chart, s1);
    problem.add_variable(3, cost::VariableKind::Bias, manifold::ChartKind::TraditionalGlobal, bias);
    const double point[3] = {0.3, -0.2, 4.0};
    const double inverse_depth[3] = {0.05, -0.04, 0.25};
    problem.add_variable(4, cost::VariableKind::Point3, manifold::ChartKind::TraditionalGlobal, point);
    problem.add_variable(5, cost::VariableKind::InverseDepth, manifold::ChartKind::TraditionalGlobal, inverse_depth);
    residuals.push_back(problem.add_residual(
        std::make_unique<models::ImuResidual>(pim, models::ImuErrorConvention::Traditional,
                                              models::ImuJacobianMode::Exact, x0),
        {0, 1, 2, 3}));
    const manifold::Pose T_BC0{Mat3::Identity(), Vec3::Zero()}, T_BC1{Mat3::Identity(), Vec3(0.11, 0.0, 0.0)};
    const models::CameraObservation cams[2] = {{euroc_like_camera(), T_BC0, Vec2(380.0, 230.0)},
                                               {euroc_like_camera(), T_BC1, Vec2(370.0, 231.0)}};
    const cost::LossFunction loss = robust ? cost::make_loss("huber", 1.0) : cost::LossFunction{};
    residuals.push_back(problem.add_residual(
        std::make_unique<models::ReprojectionResidual>(models::LandmarkModel::WorldPoint,
                                                       cost::VariableKind::NavState, cams, 2, 1.0),
        {2, 4}, loss));
    residuals.push_back(problem.add_residual(
        std::make_unique<models::ReprojectionResidual>(models::LandmarkModel::InverseDepth,
                                                       cost::VariableKind::NavState, cams, 2, 1.0, T_BC0),
        {2, 0, 5}, loss));
  }
};

void check_no_allocation(Scene& scene) {
  cost::ResidualLinearizer linearizer;
  for (cost::ResidualId id : scene.residuals) REQUIRE(linearizer.linearize(scene.problem, scene.problem.residual(id)));
  double sum = 0.0;
  AllocationScope scope;
  for (int repeat = 0; repeat < kRepeats; ++repeat) {
    for (cost::ResidualId id : scene.residuals) {
      linearizer.linearize(scene.problem, scene.problem.residual(id));
      sum += linearizer.cost();
    }
  }
  CHECK(scope.count() == 0);
  CHECK(sum > 0.0);
}

}  // namespace

TEST_CASE("the counter sees an allocation") {
  AllocationScope scope;
  auto p = std::make_unique<std::vector<double>>(100);
  CHECK(scope.count() >= 2);  // the vector object and its buffer
}

TEST_CASE("linearizing the engine's residuals allocates nothing once the buffers have grown") {
  SUBCASE("traditional chart") {
    Scene scene(manifold::ChartKind::TraditionalGlobal, false);
    check_no_allocation(scene);
  }
  SUBCASE("right-invariant chart with a robust loss") {
    Scene scene(manifold::ChartKind::RightInvariant, true);
    check_no_allocation(scene);
  }
  SUBCASE("first-estimate Jacobians") {
    Scene scene(manifold::ChartKind::TraditionalGlobal, false);
    double s[15];
    std::copy(scene.problem.variable(2).value.begin(), scene.problem.variable(2).value.begin() + 15, s);
    s[9] += 0.01;  // the first estimate's velocity differs from the value
    scene.problem.set_first_estimate(2, s);
    check_no_allocation(scene);
  }
}

TEST_CASE("evaluating a residual block allocates nothing") {
  Scene scene(manifold::ChartKind::TraditionalLocal, false);
  const cost::Residual& imu = scene.problem.residual(scene.residuals[0]);
  const double* values[4];
  manifold::ChartKind charts[4];
  for (int k = 0; k < 4; ++k) {
    values[k] = scene.problem.variable(imu.variables[k]).value.data();
    charts[k] = scene.problem.variable(imu.variables[k]).chart;
  }
  double r[15], j0[15 * 9], j1[15 * 6], j2[15 * 9], j3[15 * 6];
  double* jacobians[4] = {j0, j1, j2, j3};
  AllocationScope scope;
  for (int repeat = 0; repeat < kRepeats; ++repeat) REQUIRE(imu.block->evaluate(values, charts, r, jacobians));
  CHECK(scope.count() == 0);
}
