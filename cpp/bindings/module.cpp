#include "bindings.hpp"

NB_MODULE(_core, m) {
  m.doc() = "slamlens C++ core";
  auto lie = m.def_submodule("lie", "SO(3), SE(3), SE_2(3)");
  slamlens::bindings::bind_lie(lie);
  auto manifold = m.def_submodule("manifold", "charts: traditional and right-invariant");
  slamlens::bindings::bind_manifold(manifold);
  auto models = m.def_submodule("models", "camera, IMU and landmark models");
  slamlens::bindings::bind_models(models);
  auto cost = m.def_submodule("cost", "the running cost: variables, residuals, linear priors");
  slamlens::bindings::bind_cost(cost);
  auto solve = m.def_submodule("solve", "Gauss-Newton, Levenberg-Marquardt, marginalization, covariance");
  slamlens::bindings::bind_solve(solve);
  auto estimators = m.def_submodule("estimators", "the engine and its settings");
  slamlens::bindings::bind_estimators(estimators);
  auto sim = m.def_submodule("sim", "the photometric replay's renderer: pixel rays, box room, textures");
  slamlens::bindings::bind_sim(sim);
}
