#pragma once
// Column layout of a linearization: which variables get columns, in which order, and which 3-dof landmark
// blocks (Point3, InverseDepth) are eliminated by the Schur complement before the reduced system is solved.
#include <functional>
#include <unordered_map>
#include <vector>

#include "slamlens/cost/problem.hpp"

namespace slamlens::solve {

struct Ordering {
  // The reduced system: variables solved together, with their offsets and tangent dims.
  std::vector<cost::VariableId> reduced;
  std::vector<int> reduced_offset, reduced_dim;
  int reduced_size = 0;
  // Landmarks eliminated block by block (3x3 each) by the Schur complement.
  std::vector<cost::VariableId> landmarks;
  // The residuals the linearization runs over, and their entries in the problem (same order; valid while the
  // problem's structure is unchanged, as the ordering itself): saves a map lookup per residual per iteration.
  std::vector<cost::ResidualId> residuals;
  std::vector<const cost::Residual*> residual_entries;
  const cost::Residual& residual(const cost::Problem& problem, std::size_t i) const {
    return residual_entries.size() == residuals.size() ? *residual_entries[i] : problem.residual(residuals[i]);
  }

  // slot >= 0: reduced index; slot < 0: landmark index -slot-1; absent: no columns (held constant).
  std::unordered_map<cost::VariableId, int> slot;
  int find(cost::VariableId id, int absent = kNoColumn) const {
    const auto it = slot.find(id);
    return it == slot.end() ? absent : it->second;
  }
  static constexpr int kNoColumn = 1 << 30;

  // Scalar row of the reduced system -> variable (for naming variables in errors).
  std::vector<cost::VariableId> reduced_row_owner() const;
  int total_size() const { return reduced_size + 3 * static_cast<int>(landmarks.size()); }
};

// group(v): < 0 -> no columns; otherwise the reduced variables are ordered by (group, id).
// eliminate(v): whether v may be Schur-eliminated (only Point3/InverseDepth are, and only when no residual links
// it to another eliminated landmark, so that the landmark block stays block-diagonal).
Ordering make_ordering(const cost::Problem& problem, std::vector<cost::ResidualId> residuals,
                       const std::function<int(const cost::Variable&)>& group,
                       const std::function<bool(const cost::Variable&)>& eliminate);

// All residuals; free variables get columns, every free landmark may be eliminated if `schur_landmarks`, except
// those in `kept` (keep_in_reduced).
Ordering make_free_ordering(const cost::Problem& problem, bool schur_landmarks,
                            const std::vector<cost::VariableId>& kept = {});

// Moves the eliminated landmarks `kept` of `o` into its reduced system, each right after the last reduced
// variable it shares a residual with (after everything if none), in the order of `kept` where several follow
// the same variable. Ids in `kept` that are not eliminated landmarks of `o` are ignored.
void keep_in_reduced(const cost::Problem& problem, Ordering& o, const std::vector<cost::VariableId>& kept);

// The eliminated landmarks of `o` worth keeping in its reduced system instead, ordered by their last observer
// (see make_free_ordering, which places each right after it).
// Eliminating a landmark couples every pair of variables that observe it: every observer's column of the
// envelope factorization (envelope_cholesky.hpp) then reaches back to its first observer. A long track (a slow
// pass in P2's torus: up to 36 frames where the median is 4) thus makes dozens of columns tall, and the
// landmarks of a room revisited all along a batch fill the whole reduced system (O(n^3)). Kept and placed after
// its last observer, a landmark costs its own 3 columns of its span's height and 3 rows in the columns that
// reach over it; one seen until the end lands last (the arrowhead of a revisited room). The k widest tracks
// (wider than a 48-column panel) are kept, k chosen among 0, 1, 2, 4, ... by the envelope's leading cost,
// sum over columns of height^2, computed from the observers in O(observations) per candidate.
std::vector<cost::VariableId> long_span_landmarks(const cost::Problem& problem, const Ordering& o);

}  // namespace slamlens::solve
