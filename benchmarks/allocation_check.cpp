// Counts heap allocations in a warm Gauss-Newton step (DESIGN.md Sec. 5: nothing allocated per residual).
// Not built by CMake; after `make install`, from the repo root:
//   EIGEN=$(.venv/bin/python -c "import cmeel,os;print(os.path.join(os.path.dirname(os.path.dirname(cmeel.__file__)),'cmeel.prefix','include','eigen3'))")
//   g++ -O2 -std=c++17 -I cpp -I $EIGEN benchmarks/allocation_check.cpp build/*/libslamlens_core.a -o /tmp/alloc_check && /tmp/alloc_check
// The count must not grow with the number of residuals.
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <random>
#include "slamlens/cost/linear_prior.hpp"
#include "slamlens/cost/problem.hpp"
#include "slamlens/models/relative_position.hpp"
#include "slamlens/solve/solver.hpp"
static std::atomic<long> allocations{0};
void* operator new(std::size_t n) { ++allocations; if (void* p = std::malloc(n)) return p; throw std::bad_alloc(); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
using namespace slamlens;
int main() {
  for (int n_landmarks : {50, 200}) {
    cost::Problem p;
    std::mt19937 rng(1);
    std::normal_distribution<double> N(0, 1);
    for (int i = 0; i < 10; ++i) {
      double v[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0.5 * i, 0, 0};
      p.add_variable(i, cost::VariableKind::Pose, manifold::ChartKind::TraditionalGlobal, v);
      p.add_residual(cost::make_prior(cost::VariableKind::Pose, v, Eigen::MatrixXd::Identity(6, 6) * 10), {i});
    }
    for (int j = 0; j < n_landmarks; ++j) {
      double f[3] = {N(rng), N(rng), 5 + N(rng)};
      p.add_variable(1000 + j, cost::VariableKind::Point3, manifold::ChartKind::TraditionalGlobal, f);
      for (int k = 0; k < 5; ++k) {
        int i = (j + 2 * k) % 10;
        p.add_residual(std::make_unique<models::RelativePositionResidual>(Vec3(f[0], f[1], f[2]), Mat3::Identity()),
                       {i, 1000 + j});
      }
    }
    solve::Solver s;
    s.gauss_newton_step(p);
    long before = allocations;
    s.gauss_newton_step(p);
    long step = allocations - before;
    before = allocations;
    p.cost();
    std::printf("%d landmarks (%zu residuals): allocations in a warm GN step %ld, in cost() %ld\n", n_landmarks,
                p.num_residuals(), step, allocations - before);
  }
}
