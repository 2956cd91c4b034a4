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

void keep_in_reduced(const cost::Problem& problem, Ordering& o, const std::vector<cost::VariableId>& kept) {
  if (kept.empty()) return;
  std::unordered_set<cost::VariableId> keep;
  for (cost::VariableId lid : kept) {
    const int s = o.find(lid);
    if (s < 0 && s != Ordering::kNoColumn) keep.insert(lid);  // an eliminated landmark of o
  }
  std::vector<cost::VariableId> landmarks;
  landmarks.reserve(o.landmarks.size());
  for (cost::VariableId lid : o.landmarks) {
    if (keep.count(lid)) continue;
    o.slot[lid] = -static_cast<int>(landmarks.size()) - 1;
    landmarks.push_back(lid);
  }
  o.landmarks = std::move(landmarks);
  // after[i]: the kept landmarks placed right after reduced variable i; the last entry: those coupled to none.
  // Placed there, a landmark's own 3 columns span its observers but the observers' columns do not reach back to
  // it (it comes after them): 3 tall columns in the factor's envelope instead of a wider band for every observer.
  const std::size_t nb = o.reduced.size();
  std::vector<std::vector<cost::VariableId>> after(nb + 1);
  for (cost::VariableId lid : kept) {
    if (!keep.count(lid)) continue;
    int last = -1;
    for (cost::ResidualId rid : problem.variable(lid).residuals) {
      for (cost::VariableId other : problem.residual(rid).variables) {
        const int t = o.find(other);
        if (t >= 0 && t != Ordering::kNoColumn) last = std::max(last, t);
      }
    }
    after[last < 0 ? nb : static_cast<std::size_t>(last)].push_back(lid);
  }
  std::vector<cost::VariableId> order;
  order.reserve(nb + keep.size());
  for (std::size_t i = 0; i <= nb; ++i) {
    if (i < nb) order.push_back(o.reduced[i]);
    order.insert(order.end(), after[i].begin(), after[i].end());
  }
  o.reduced = std::move(order);
  o.reduced_offset.clear();
  o.reduced_dim.clear();
  o.reduced_size = 0;
  for (std::size_t i = 0; i < o.reduced.size(); ++i) {
    const cost::VariableId vid = o.reduced[i];
    o.slot[vid] = static_cast<int>(i);
    o.reduced_offset.push_back(o.reduced_size);
    o.reduced_dim.push_back(problem.variable(vid).tangent());
    o.reduced_size += problem.variable(vid).tangent();
  }
}

Ordering make_free_ordering(const cost::Problem& problem, bool schur_landmarks,
                            const std::vector<cost::VariableId>& kept) {
  std::vector<cost::ResidualId> all;
  all.reserve(problem.num_residuals());
  for (const auto& [rid, r] : problem.residuals()) all.push_back(rid);
  Ordering o = make_ordering(
      problem, std::move(all), [](const cost::Variable& v) { return v.fixed ? -1 : 0; },
      [&](const cost::Variable&) { return schur_landmarks; });
  keep_in_reduced(problem, o, kept);
  return o;
}

std::vector<cost::VariableId> long_span_landmarks(const cost::Problem& problem, const Ordering& o) {
  const int nb = static_cast<int>(o.reduced.size());
  // Each eliminated landmark: its observers (reduced indices), the first and last of them, its span in unknowns.
  struct Track {
    int first, last;
    double span;
    cost::VariableId id;
    std::vector<int> observers;
  };
  std::vector<Track> tracks;
  tracks.reserve(o.landmarks.size());
  for (cost::VariableId lid : o.landmarks) {
    Track t{nb, -1, 0.0, lid, {}};
    for (cost::ResidualId rid : problem.variable(lid).residuals) {
      for (cost::VariableId other : problem.residual(rid).variables) {
        const int s = o.find(other);
        if (s < 0 || s == Ordering::kNoColumn) continue;
        t.observers.push_back(s);
        t.first = std::min(t.first, s);
        t.last = std::max(t.last, s);
      }
    }
    if (t.last < 0) continue;
    std::sort(t.observers.begin(), t.observers.end());
    t.observers.erase(std::unique(t.observers.begin(), t.observers.end()), t.observers.end());
    t.span = o.reduced_offset[t.last] + o.reduced_dim[t.last] - o.reduced_offset[t.first];
    tracks.push_back(std::move(t));
  }
  std::sort(tracks.begin(), tracks.end(), [](const Track& a, const Track& b) { return a.span > b.span; });
  // The reach of each reduced variable's column through the residuals without an eliminated landmark (IMU,
  // priors): the first reduced index it is coupled to.
  std::vector<int> base_reach(nb);
  for (int r = 0; r < nb; ++r) base_reach[r] = r;
  std::vector<int> slots;
  for (std::size_t i = 0; i < o.residuals.size(); ++i) {
    slots.clear();
    bool via_landmark = false;
    for (cost::VariableId v : o.residual(problem, i).variables) {
      const int s = o.find(v);
      if (s == Ordering::kNoColumn) continue;
      if (s < 0) via_landmark = true;
      else slots.push_back(s);
    }
    if (via_landmark || slots.empty()) continue;
    const int lo = *std::min_element(slots.begin(), slots.end());
    for (int s : slots) base_reach[s] = std::min(base_reach[s], lo);
  }
  // Multiply-adds of the envelope factorization (its leading term, sum over columns of height^2) when the k
  // widest tracks are kept, each placed after its last observer (place_after_last_coupled): eliminated ones reach
  // every observer's column back to their first observer; each kept one inserts 3 rows after its last observer
  // (lengthening the columns whose reach covers them) and has 3 columns reaching back to its first observer.
  std::vector<int> reach(nb), inserted(nb + 1);
  auto flops = [&](std::size_t k) {
    reach = base_reach;
    for (std::size_t i = k; i < tracks.size(); ++i) {
      for (int s : tracks[i].observers) reach[s] = std::min(reach[s], tracks[i].first);
    }
    std::fill(inserted.begin(), inserted.end(), 0);
    for (std::size_t i = 0; i < k; ++i) inserted[tracks[i].last + 1] += 3;
    for (int r = 1; r <= nb; ++r) inserted[r] += inserted[r - 1];
    auto row = [&](int r) { return static_cast<double>(o.reduced_offset[r] + inserted[r]); };
    double f = 0.0;
    for (int r = 0; r < nb; ++r) {
      const double h = row(r) - row(reach[r]) + o.reduced_dim[r];
      f += o.reduced_dim[r] * h * h;
    }
    for (std::size_t i = 0; i < k; ++i) {
      const double h = row(tracks[i].last) + o.reduced_dim[tracks[i].last] + 3.0 - row(tracks[i].first);
      f += 3.0 * h * h;
    }
    return f;
  };
  // Only tracks wider than a panel of the factorization (EnvelopeCholesky, 48 columns) are worth keeping: a
  // narrower one leaves the band below a panel's width, where the panels' own cost dominates the model's.
  constexpr double kMinSpan = 48.0;
  std::size_t wide = 0;
  while (wide < tracks.size() && tracks[wide].span > kMinSpan) ++wide;
  // Candidates: keep none, all wide ones, and the 1, 2, 4, ... widest (then every 1/16 of them), cheapest wins.
  std::vector<std::size_t> candidates{0, wide};
  for (std::size_t k = 1; k < wide; k = k < 16 ? 2 * k : k + std::max<std::size_t>(1, wide / 16)) {
    candidates.push_back(k);
  }
  std::size_t best_k = 0;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t k : candidates) {
    const double f = flops(k);
    if (f < best || (f == best && k < best_k)) best = f, best_k = k;
  }
  // By last observer: landmarks placed after the same variable keep that order (place_after_last_coupled).
  std::stable_sort(tracks.begin(), tracks.begin() + best_k, [](const Track& a, const Track& b) { return a.last < b.last; });
  std::vector<cost::VariableId> kept;
  for (std::size_t k = 0; k < best_k; ++k) kept.push_back(tracks[k].id);
  return kept;
}

}  // namespace slamlens::solve
