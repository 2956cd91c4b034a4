#include "slamlens/solve/ordering.hpp"

#include <algorithm>
#include <limits>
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

Ordering make_free_ordering(const cost::Problem& problem, bool schur_landmarks,
                            const std::vector<cost::VariableId>& kept) {
  std::vector<cost::ResidualId> all;
  all.reserve(problem.num_residuals());
  for (const auto& [rid, r] : problem.residuals()) all.push_back(rid);
  std::unordered_map<cost::VariableId, int> kept_rank;  // kept landmarks go last, in the order given
  for (std::size_t i = 0; i < kept.size(); ++i) kept_rank.emplace(kept[i], static_cast<int>(i) + 1);
  return make_ordering(
      problem, std::move(all),
      [&](const cost::Variable& v) {
        if (v.fixed) return -1;
        const auto it = kept_rank.find(v.id);
        return it == kept_rank.end() ? 0 : it->second;
      },
      [&](const cost::Variable& v) { return schur_landmarks && !kept_rank.count(v.id); });
}

std::vector<cost::VariableId> long_span_landmarks(const cost::Problem& problem, const Ordering& o) {
  // (span in reduced unknowns, first coupled row, id) of every eliminated landmark.
  struct Span {
    double span;
    int first;
    cost::VariableId id;
  };
  std::vector<Span> spans;
  spans.reserve(o.landmarks.size());
  for (cost::VariableId lid : o.landmarks) {
    int first = o.reduced_size, last = 0;
    for (cost::ResidualId rid : problem.variable(lid).residuals) {
      for (cost::VariableId other : problem.residual(rid).variables) {
        const int s = o.find(other);
        if (s < 0 || s == Ordering::kNoColumn) continue;
        first = std::min(first, o.reduced_offset[s]);
        last = std::max(last, o.reduced_offset[s] + o.reduced_dim[s]);
      }
    }
    spans.push_back({static_cast<double>(std::max(0, last - first)), first, lid});
  }
  std::sort(spans.begin(), spans.end(), [](const Span& a, const Span& b) { return a.span > b.span; });
  const double n = o.reduced_size;
  // The band left by the eliminated landmarks is at least that of the other residuals (IMU: two states);
  // taking the landmarks' alone only favours eliminating.
  std::size_t best_k = 0;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k <= spans.size(); ++k) {
    const double b = k < spans.size() ? spans[k].span : 0.0;
    const double n_k = n + 3.0 * static_cast<double>(k);
    const double flops = n * b * b + 3.0 * static_cast<double>(k) * n_k * n_k;
    if (flops < best) best = flops, best_k = k;
  }
  // By first coupled row: the envelope's panels of kept columns then start as low as their landmarks allow.
  std::stable_sort(spans.begin(), spans.begin() + best_k,
                   [](const Span& a, const Span& b) { return a.first < b.first; });
  std::vector<cost::VariableId> kept;
  for (std::size_t k = 0; k < best_k; ++k) kept.push_back(spans[k].id);
  return kept;
}

}  // namespace slamlens::solve
