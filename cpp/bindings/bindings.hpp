#pragma once
// Each layer binds itself into its own submodule of slamlens._core (one file per layer).
#include <nanobind/nanobind.h>

namespace slamlens::bindings {

void bind_lie(nanobind::module_& m);
void bind_manifold(nanobind::module_& m);
void bind_models(nanobind::module_& m);
void bind_cost(nanobind::module_& m);
void bind_solve(nanobind::module_& m);
void bind_estimators(nanobind::module_& m);
void bind_sim(nanobind::module_& m);

}  // namespace slamlens::bindings
