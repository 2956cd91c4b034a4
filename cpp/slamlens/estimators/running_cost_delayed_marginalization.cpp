// Delayed marginalization of a leaving state whose prior would be dense over landmarks (settings
// delayed_marginalization).
//
// Marginalizing a state x_a eliminates it from the residuals touching it (P1 Alg. 4): the prior couples every
// variable of those residuals. When x_a's views are of landmarks that stay -- re-anchored out of x_a, or
// triangulated in a later anchor -- the prior is dense over them, so none of them can be eliminated as a 3x3
// block (solve/ordering.hpp) and each adds 3 unknowns to the dense reduced system until it leaves (with its new
// anchor, the next marginalization). One second into a run every landmark still tracked shares the first frame
// as anchor: ~140 landmarks, 420 dense unknowns next to ~330, and cohorts born together leave together again.
// Instead, x_a stays one more frame as a variable whose residuals are frozen at their linearization
// (cost/linearized_residual.hpp): each view still touches one landmark, the landmarks stay 3x3 blocks, x_a adds
// its 15 unknowns. At the next marginalization x_a is eliminated from the frozen residuals, which gives the
// prior eliminating it now would have given (same linearization point, a linear elimination done later),
// together with the landmarks that leave then. The estimate is the same to round-off and to the cost's constant
// (the frozen residuals keep the part of ||C(x*)||^2 a prior drops, which moves a relative convergence test).
#include <set>

#include "slamlens/cost/linearized_residual.hpp"
#include "slamlens/estimators/running_cost.hpp"

namespace slamlens::estimators {

// Delaying costs the states' own unknowns for a frame, marginalizing now 3 per staying landmark in the prior.
bool RunningCost::delaying_pays(const std::vector<cost::VariableId>& states,
                                const std::vector<cost::VariableId>& leaving_landmarks) const {
  if (!settings_.reanchors_landmarks() || !settings_.delayed_marginalization || settings_.drop_shared_observations) {
    return false;
  }
  const std::set<cost::VariableId> leaving(leaving_landmarks.begin(), leaving_landmarks.end());
  std::set<cost::VariableId> staying;
  int state_unknowns = 0;
  for (cost::VariableId id : states) state_unknowns += problem_.variable(id).tangent();
  for (cost::ResidualId rid : problem_.residuals_touching(states)) {
    for (cost::VariableId v : problem_.residual(rid).variables) {
      if (v >= kLandmarkBase && !leaving.count(v)) staying.insert(v);
    }
  }
  return 3 * static_cast<int>(staying.size()) > state_unknowns;
}

// The residuals touching the states are frozen one by one (priors whose Jacobian is already fixed are linear
// as they are); with first-estimate Jacobians their other variables get a first estimate as a prior's blanket
// does (Solver::marginalize).
void RunningCost::keep_linearized(const std::vector<cost::VariableId>& states) {
  const bool fixed = settings_.prior_jacobian == PriorJacobian::Fixed;
  std::set<cost::VariableId> blanket;
  for (cost::ResidualId rid : problem_.residuals_touching(states)) {
    const cost::Residual& r = problem_.residual(rid);
    const auto* prior = dynamic_cast<const cost::LinearPriorResidual*>(r.block.get());
    if (prior != nullptr && prior->fixed_jacobian() && r.loss.kind == cost::LossFunction::Kind::Trivial) continue;
    std::unique_ptr<cost::LinearPriorResidual> frozen = cost::linearized_residual(problem_, r, fixed);
    std::vector<cost::VariableId> variables = r.variables;
    problem_.remove_residual(rid);
    if (frozen == nullptr) continue;
    blanket.insert(variables.begin(), variables.end());
    problem_.add_residual(std::move(frozen), std::move(variables));
  }
  if (settings_.fej) {
    for (cost::VariableId id : blanket) {
      const cost::Variable& v = problem_.variable(id);
      if (!v.has_first_estimate) problem_.set_first_estimate(id, v.value.data());
    }
  }
  linearized_states_ = states;
}

}  // namespace slamlens::estimators
