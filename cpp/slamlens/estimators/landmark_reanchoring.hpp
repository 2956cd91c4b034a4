#pragma once
// Re-anchoring an inverse-depth landmark (P2 eq. 42) in another body pose's camera, in the running cost itself:
// its value, and its columns in every linear prior that holds it.
//
// With l = g(x_a, x_b, l') the landmark's inverse depth in the old anchor's camera as a function of the new one
// (models/inverse_depth_transfer.hpp), a prior r = R_l (l [-] l*) + R_rest (...) + r0 becomes, to first order at
// its linearization point (x_a*, x_b*, l'* = g^-1(x_a*, x_b*, l*)),
//     R_l G_l' (l' - l'*) + R_l G_a (x_a [-] x_a*) + R_l G_b (x_b [-] x_b*) + R_rest (...) + r0,
// G = dg at that point in each pose's chart (cost/linear_prior_substitution.hpp): the same Gauss-Newton step and
// the same information on the poses as before. x_a or x_b not yet in the prior join it (linearization point: its
// first estimate if it has one, else its current value). Afterwards no term of the landmark depends on x_a
// except through x_a's own views, so x_a can be marginalized while the landmark stays: the views before and after
// keep their information coupling, as with a world point (GTSAM's fixed-lag smoother keeps a point until its
// last observation leaves).
#include <vector>

#include "slamlens/cost/problem.hpp"
#include "slamlens/manifold/pose.hpp"

namespace slamlens::estimators {

struct Reanchoring {
  cost::VariableId landmark = 0;    // InverseDepth, anchored in the camera T_BC of body variable old_anchor
  cost::VariableId old_anchor = 0;  // NavState or Pose
  cost::VariableId new_anchor = 0;
};

// Afterwards each landmark is anchored in the same camera of its new_anchor. All of them are done together, so
// that each prior is rewritten once. Reprojection residuals are the caller's: remove them and add them again with
// the new anchor (only priors are rewritten here). Returns, per item, whether it was done; an item is skipped,
// changing nothing, when the point is not in front of the new anchor's camera at the current values or at a
// prior's linearization point. first_estimate_jacobians: the landmark's first estimate becomes its linearization
// point in the (first) prior, and a pose joining a prior gets its current value as first estimate (as
// solve::Solver::marginalize does); otherwise a stale first estimate of the landmark is cleared.
std::vector<bool> reanchor_inverse_depth(cost::Problem& problem, const std::vector<Reanchoring>& items,
                                         const manifold::Pose& T_BC, bool first_estimate_jacobians);

}  // namespace slamlens::estimators
