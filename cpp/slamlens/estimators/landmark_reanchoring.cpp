#include "slamlens/estimators/landmark_reanchoring.hpp"

#include <algorithm>
#include <map>
#include <stdexcept>
#include <string>

#include "slamlens/cost/linear_prior.hpp"
#include "slamlens/cost/linear_prior_substitution.hpp"
#include "slamlens/cost/storage.hpp"
#include "slamlens/manifold/chart_jacobians.hpp"
#include "slamlens/models/inverse_depth_transfer.hpp"

namespace slamlens::estimators {

namespace {

manifold::Pose pose_of(cost::VariableKind kind, const double* s) {
  if (kind != cost::VariableKind::NavState && kind != cost::VariableKind::Pose) {
    throw std::invalid_argument("reanchor_inverse_depth: an anchor must be a NavState or Pose variable");
  }
  return cost::load_body_pose(kind, s);
}

// d l / d(dtheta, dp) in the global chart -> d l / d(tangent of the variable's chart) at its point s.
Eigen::MatrixXd in_chart(const models::Mat36& G, const cost::Variable& v, const double* s) {
  if (v.kind == cost::VariableKind::NavState) {
    Eigen::Matrix<double, 3, 9> Gn = Eigen::Matrix<double, 3, 9>::Zero();
    Gn.leftCols<3>() = G.leftCols<3>();
    Gn.rightCols<3>() = G.rightCols<3>();
    return Gn * manifold::nav_chart_to_global(v.chart, cost::load_nav_state(s));
  }
  return G * manifold::pose_chart_to_global(v.chart, cost::load_pose(s));
}

// A prior's rewrite: the poses joining it and one substitution per re-anchored landmark it holds.
struct PriorRewrite {
  std::vector<cost::PriorVariable> added;
  std::vector<cost::PriorSubstitution> substitutions;
};

// The substitution of one landmark in one prior, or false if the point is behind the new camera at the prior's
// linearization point. Poses not in the prior (nor already added to it) are appended to `rewrite.added`.
bool landmark_substitution(const cost::Problem& problem, const cost::Residual& r, const cost::LinearPriorResidual& prior,
                           const Reanchoring& item, const manifold::Pose& T_BC, PriorRewrite& rewrite,
                           cost::PriorSubstitution& out) {
  auto point_of = [&](const cost::Variable& v) -> std::vector<double> {
    const auto it = std::find(r.variables.begin(), r.variables.end(), v.id);
    if (it != r.variables.end()) return prior.linearization_point()[it - r.variables.begin()];
    for (const cost::PriorVariable& a : rewrite.added) {
      if (a.id == v.id) return a.linearization_point;
    }
    const double* s = v.has_first_estimate ? v.first_estimate.data() : v.value.data();
    rewrite.added.push_back({v.id, v.kind, std::vector<double>(s, s + v.storage())});
    return rewrite.added.back().linearization_point;
  };
  const cost::Variable& va = problem.variable(item.old_anchor);
  const cost::Variable& vb = problem.variable(item.new_anchor);
  const std::size_t added_before = rewrite.added.size();
  const Vec3 l_star(point_of(problem.variable(item.landmark)).data());
  const std::vector<double> a_star = point_of(va), b_star = point_of(vb);
  const manifold::Pose xa = pose_of(va.kind, a_star.data()), xb = pose_of(vb.kind, b_star.data());
  const models::InverseDepthTransfer forward = models::transfer_inverse_depth(l_star, xa, xb, T_BC);
  // g and its Jacobians at (x_a*, x_b*, l'*): l = the transfer of l' from x_b back to x_a.
  const models::InverseDepthTransfer back =
      forward.ok ? models::transfer_inverse_depth(forward.l, xb, xa, T_BC) : models::InverseDepthTransfer{};
  if (!back.ok) {
    rewrite.added.resize(added_before);
    return false;
  }
  out.variable = item.landmark;
  out.linearization_point.assign(forward.l.data(), forward.l.data() + 3);
  out.terms = {{item.landmark, back.d_landmark},
               {item.old_anchor, in_chart(back.d_target, va, a_star.data())},
               {item.new_anchor, in_chart(back.d_source, vb, b_star.data())}};
  return true;
}

}  // namespace

std::vector<bool> reanchor_inverse_depth(cost::Problem& problem, const std::vector<Reanchoring>& items,
                                         const manifold::Pose& T_BC, bool first_estimate_jacobians) {
  std::vector<bool> done(items.size(), false);
  std::map<cost::ResidualId, PriorRewrite> rewrites;
  std::vector<Vec3> values(items.size());
  std::vector<std::vector<double>> first_estimates(items.size());
  for (std::size_t i = 0; i < items.size(); ++i) {
    const Reanchoring& item = items[i];
    const cost::Variable& lm = problem.variable(item.landmark);
    if (lm.kind != cost::VariableKind::InverseDepth) {
      throw std::invalid_argument("reanchor_inverse_depth: variable " + std::to_string(item.landmark) +
                                  " is not an inverse-depth landmark");
    }
    const cost::Variable& va = problem.variable(item.old_anchor);
    const cost::Variable& vb = problem.variable(item.new_anchor);
    const models::InverseDepthTransfer now = models::transfer_inverse_depth(
        Vec3(lm.value.data()), pose_of(va.kind, va.value.data()), pose_of(vb.kind, vb.value.data()), T_BC);
    if (!now.ok) continue;
    // All of this landmark's substitutions, or none (the rewrites of the priors are kept apart until then).
    std::map<cost::ResidualId, PriorRewrite> trial;
    std::vector<std::pair<cost::ResidualId, cost::PriorSubstitution>> subs;
    bool ok = true;
    for (cost::ResidualId rid : lm.residuals) {
      const cost::Residual& r = problem.residual(rid);
      const auto* prior = dynamic_cast<const cost::LinearPriorResidual*>(r.block.get());
      if (prior == nullptr) continue;
      auto it = rewrites.find(rid);
      PriorRewrite& w = trial.emplace(rid, it == rewrites.end() ? PriorRewrite{} : it->second).first->second;
      w.substitutions.clear();
      cost::PriorSubstitution s;
      if (!(ok = landmark_substitution(problem, r, *prior, item, T_BC, w, s))) break;
      subs.emplace_back(rid, std::move(s));
    }
    if (!ok) continue;
    for (auto& [rid, s] : subs) {
      PriorRewrite& w = rewrites[rid];
      w.added = trial[rid].added;
      w.substitutions.push_back(std::move(s));
    }
    values[i] = now.l;
    if (!subs.empty()) first_estimates[i] = subs.front().second.linearization_point;
    done[i] = true;
  }

  for (const auto& [rid, w] : rewrites) {
    cost::substitute_in_prior(problem, rid, w.added, w.substitutions);
    if (!first_estimate_jacobians) continue;
    for (const cost::PriorVariable& v : w.added) {
      if (!problem.variable(v.id).has_first_estimate) problem.set_first_estimate(v.id, v.linearization_point.data());
    }
  }
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (!done[i]) continue;
    const cost::VariableId id = items[i].landmark;
    problem.set_value(id, values[i].data());
    if (first_estimate_jacobians && !first_estimates[i].empty()) {
      problem.set_first_estimate(id, first_estimates[i].data());
    } else if (problem.variable(id).has_first_estimate) {
      problem.clear_first_estimate(id);
    }
  }
  return done;
}

}  // namespace slamlens::estimators
