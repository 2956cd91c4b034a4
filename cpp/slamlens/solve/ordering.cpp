#include "slamlens/solve/ordering.hpp"

#include <algorithm>
#include <unordered_set>
#include <utility>

namespace slamlens::solve {

std::vector<cost::VariableId> Ordering::reduced_row_owner() const {
  std::vector<cost::VariableId> owner(reduced_size);
  for (std::size_t i = 0; i < reduced.size(); ++i) {
    std::fill_n(owner.begin() + reduced_offset[i], reduced_dim[i], reduced[i]);
  }
  return owner;
}

Ordering make_ordering(const cost::Problem& problem, std::vector<cost::ResidualId> residuals,
                       const std::function<int(const cost::Variable&)>& group,
                       const std::function<bool(const cost::Variable&)>& eliminate) {
  Ordering o;
  o.residuals = std::move(residuals);
  // Sorted vectors rather than node-based sets: this runs whenever the structure changes (every frame).
  std::vector<cost::VariableId> touched;
  o.residual_entries.reserve(o.residuals.size());
  for (cost::ResidualId rid : o.residuals) {
    const cost::Residual& r = problem.residual(rid);
    o.residual_entries.push_back(&r);
    touched.insert(touched.end(), r.variables.begin(), r.variables.end());
  }
  std::sort(touched.begin(), touched.end());
  touched.erase(std::unique(touched.begin(), touched.end()), touched.end());
  // Landmarks first (greedy independent set in the residual graph restricted to `residuals`).
  std::vector<cost::ResidualId> in_subset(o.residuals);
  std::sort(in_subset.begin(), in_subset.end());
  in_subset.erase(std::unique(in_subset.begin(), in_subset.end()), in_subset.end());
  const bool all_residuals = in_subset.size() == problem.num_residuals();
  std::unordered_set<cost::VariableId> eliminated;
  for (cost::VariableId vid : touched) {
    const cost::Variable& v = problem.variable(vid);
    if (group(v) < 0 || !eliminate(v)) continue;
    if (v.kind != cost::VariableKind::Point3 && v.kind != cost::VariableKind::InverseDepth) continue;
    bool independent = true;
    for (cost::ResidualId rid : v.residuals) {
      if (!all_residuals && !std::binary_search(in_subset.begin(), in_subset.end(), rid)) continue;
      for (cost::VariableId other : problem.residual(rid).variables) {
        if (other != vid && eliminated.count(other)) independent = false;
      }
    }
    if (independent) eliminated.insert(vid);
  }
  std::vector<std::pair<int, cost::VariableId>> reduced;
  o.slot.reserve(touched.size());
  for (cost::VariableId vid : touched) {
    const cost::Variable& v = problem.variable(vid);
    const int g = group(v);
    if (g < 0) continue;
    if (eliminated.count(vid)) {
      o.slot[vid] = -static_cast<int>(o.landmarks.size()) - 1;
      o.landmarks.push_back(vid);
    } else {
      reduced.emplace_back(g, vid);
    }
  }
  std::sort(reduced.begin(), reduced.end());
  for (const auto& [g, vid] : reduced) {
    o.slot[vid] = static_cast<int>(o.reduced.size());
    o.reduced.push_back(vid);
    o.reduced_offset.push_back(o.reduced_size);
    o.reduced_dim.push_back(problem.variable(vid).tangent());
    o.reduced_size += problem.variable(vid).tangent();
  }
  return o;
}

Ordering make_free_ordering(const cost::Problem& problem, bool schur_landmarks) {
  std::vector<cost::ResidualId> all;
  all.reserve(problem.num_residuals());
  for (const auto& [rid, r] : problem.residuals()) all.push_back(rid);
  return make_ordering(
      problem, std::move(all), [](const cost::Variable& v) { return v.fixed ? -1 : 0; },
      [schur_landmarks](const cost::Variable&) { return schur_landmarks; });
}

}  // namespace slamlens::solve
