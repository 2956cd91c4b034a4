#include "slamlens/solve/incremental_solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Cholesky>

#include "slamlens/cost/variable_chart.hpp"
#include "slamlens/solve/errors.hpp"

namespace slamlens::solve {

namespace {

using ConstMap = Eigen::Map<const Eigen::MatrixXd>;
using Map = Eigen::Map<Eigen::MatrixXd>;
constexpr int kUnchanged = std::numeric_limits<int>::max();
struct UndeterminedLandmarks {};

bool eliminated_kind(cost::VariableKind kind) {
  return kind == cost::VariableKind::Point3 || kind == cost::VariableKind::InverseDepth;
}

}  // namespace

void IncrementalSolver::VariableState::relinearize() {
  double x[cost::kMaxStorageDim];
  cost::storage_plus(kind, chart, theta.data(), delta.data(), x);
  std::copy(x, x + cost::storage_dim(kind), theta.begin());
  delta.fill(0.0);
}

void IncrementalSolver::reset() {
  valid_ = false;
  deferred_ = false;  // the caller moves the values: the kept-back solution is stale
}

void IncrementalSolver::start(cost::Problem& problem) {
  variables_.clear();
  cache_.clear();
  landmarks_.clear();
  columns_.clear();
  pool_.clear();
  n_ = 0;
  g_.resize(0);
  x_.resize(0);
  next_new_ = 0;
  changed_.clear();
  over_threshold_.clear();
  rebuilt_.clear();
  tail_landmarks_.clear();
  tail_column_ = 0;
  deferred_ = false;
  factor_ = EnvelopeCholesky();
  problem.record_removals(true);  // from now on: what this solver must take out of its system
  problem_id_ = problem.instance_id();
  first_changed_ = kUnchanged;
  valid_ = true;
}

IncrementalSolver::VariableState& IncrementalSolver::register_variable(const cost::Problem& problem,
                                                                         cost::VariableId id) {
  const auto it = variables_.find(id);
  if (it != variables_.end()) return it->second;
  const cost::Variable& v = problem.variable(id);
  if (v.fixed) throw std::invalid_argument("incremental solver: variable " + std::to_string(id) + " is fixed");
  VariableState s;
  s.dim = v.tangent();
  s.kind = v.kind;
  s.chart = v.chart;
  std::copy(v.value.begin(), v.value.end(), s.theta.begin());
  if (!eliminated_kind(v.kind)) {
    // Appended: the order of first appearance (a frame's states after the previous frame's).
    s.reduced = static_cast<int>(columns_.size());
    columns_.push_back({id, n_, s.dim, {}});
    n_ += s.dim;
    g_.conservativeResize(n_);
    g_.tail(s.dim).setZero();
  }
  VariableState& state = variables_.emplace(id, s).first->second;  // stays put: an unordered_map's nodes do not move
  (s.reduced >= 0 ? columns_.back().state : landmarks_[id].state) = &state;
  return state;
}

double* IncrementalSolver::block(int row, int col) {
  Column& c = columns_[col];
  auto it = std::lower_bound(c.entries.begin(), c.entries.end(), row,
                             [](const Entry& e, int r) { return e.row < r; });
  if (it != c.entries.end() && it->row == row) return pool_.data() + it->offset;
  const std::size_t offset = pool_.size();
  pool_.resize(offset + static_cast<std::size_t>(columns_[row].dim) * c.dim, 0.0);
  c.entries.insert(it, {row, offset});
  return pool_.data() + offset;
}

void IncrementalSolver::add_reduced_terms(const CachedResidual& c, double sign) {
  if (c.rows == 0) return;
  const int m = c.rows;
  const Eigen::Map<const Eigen::VectorXd> r(c.r.data(), m);
  for (std::size_t a = 0; a < c.vars.size(); ++a) {
    const VariableState& va = variables_.at(c.vars[a]);
    if (va.reduced < 0) continue;
    touch(va.reduced);
    const ConstMap Ja(c.J.data() + static_cast<std::size_t>(m) * c.column[a], m, va.dim);
    g_.segment(columns_[va.reduced].offset, va.dim).noalias() += sign * (Ja.transpose() * r);
    for (std::size_t b = 0; b < c.vars.size(); ++b) {
      const VariableState& vb = variables_.at(c.vars[b]);
      if (vb.reduced < va.reduced) continue;  // the upper block triangle: (a, b) with a's column <= b's
      const ConstMap Jb(c.J.data() + static_cast<std::size_t>(m) * c.column[b], m, vb.dim);
      Map(block(va.reduced, vb.reduced), va.dim, vb.dim).noalias() += sign * (Ja.transpose() * Jb);
    }
  }
}

void IncrementalSolver::add_landmark(cost::VariableId id, Landmark& l, double sign) {
  if (sign < 0.0) {
    if (!l.in_system) return;
    remove_residual_terms(l);
    add_schur_complement(l, 1.0);  // undone with the values that were subtracted
    l.in_system = false;
    return;
  }
  couplings_.clear();
  l.couplings.clear();
  if (l.residuals.empty()) return;  // no views left (the variable leaves with them): not in the system
  Mat3 H_ll = Mat3::Zero();
  Vec3 b = Vec3::Zero();
  for (cost::ResidualId rid : l.residuals) {
    CachedResidual& c = cache_.at(rid);
    c.in_system = true;
    if (c.rows == 0) continue;
    add_reduced_terms(c, 1.0);
    const int m = c.rows;
    std::size_t k = 0;
    while (c.vars[k] != id) ++k;
    const ConstMap Jl(c.J.data() + static_cast<std::size_t>(m) * c.column[k], m, 3);
    H_ll.noalias() += Jl.transpose() * Jl;
    b.noalias() += Jl.transpose() * Eigen::Map<const Eigen::VectorXd>(c.r.data(), m);
    for (std::size_t a = 0; a < c.vars.size(); ++a) {
      if (a == k) continue;
      const VariableState& va = variables_.at(c.vars[a]);
      auto it = std::find_if(couplings_.begin(), couplings_.end(),
                             [&](const Coupling& x) { return x.reduced == va.reduced; });
      if (it == couplings_.end()) {
        couplings_.push_back({va.reduced, Eigen::Matrix<double, cost::kMaxTangentDim, 3>::Zero()});
        it = couplings_.end() - 1;
      }
      const ConstMap Ja(c.J.data() + static_cast<std::size_t>(m) * c.column[a], m, va.dim);
      it->W.topRows(va.dim).noalias() += Ja.transpose() * Jl;
    }
  }
  const Eigen::LLT<Mat3> llt(H_ll);
  bool ok = llt.info() == Eigen::Success;
  for (int i = 0; i < 3 && ok; ++i) {
    const double pivot = llt.matrixL()(i, i) * llt.matrixL()(i, i);
    ok = std::isfinite(pivot) && pivot > rank_tolerance_ * H_ll(i, i);
  }
  if (!ok) {
    // Left out of the system (consistently: nothing of it was added); step() reports it after the others.
    remove_residual_terms(l);
    undetermined_.push_back(id);
    return;
  }
  l.H_inv = llt.solve(Mat3::Identity());
  l.b = b;
  l.couplings = couplings_;
  l.reach = 0;
  for (const Coupling& c : l.couplings) {
    l.reach = std::max(l.reach, columns_[c.reduced].offset + columns_[c.reduced].dim);
  }
  add_schur_complement(l, -1.0);
  l.in_system = true;
  rebuilt_.push_back(id);
}

void IncrementalSolver::remove_residual_terms(const Landmark& l) {
  for (cost::ResidualId rid : l.residuals) {
    CachedResidual& c = cache_.at(rid);
    if (c.in_system) add_reduced_terms(c, -1.0);
    c.in_system = false;
  }
}

void IncrementalSolver::add_schur_complement(const Landmark& l, double sign) {
  // sign -1: H_rr -= W_a H_ll^{-1} W_b^T and g_r -= W_a H_ll^{-1} b_l (the landmark eliminated); +1 undoes it
  // with the same products (added or subtracted as they are, so that undoing restores H and g exactly).
  const auto accumulate = [sign](auto&& target, const auto& term) {
    if (sign > 0.0) {
      target += term;
    } else {
      target -= term;
    }
  };
  for (const Coupling& ca : l.couplings) {
    const int da = columns_[ca.reduced].dim;
    touch(ca.reduced);
    const Eigen::Matrix<double, Eigen::Dynamic, 3, 0, cost::kMaxTangentDim, 3> WaHinv = ca.W.topRows(da) * l.H_inv;
    accumulate(g_.segment(columns_[ca.reduced].offset, da), WaHinv * l.b);
    for (const Coupling& cb : l.couplings) {
      if (cb.reduced < ca.reduced) continue;
      const int db = columns_[cb.reduced].dim;
      accumulate(Map(block(ca.reduced, cb.reduced), da, db).noalias(), WaHinv * cb.W.topRows(db).transpose());
    }
  }
}

void IncrementalSolver::linearize(cost::Problem& problem, cost::ResidualId id) {
  const cost::Residual& r = problem.residual(id);
  CachedResidual& c = cache_[id];
  if (c.vars.empty()) {
    c.vars = r.variables;
    c.column.resize(c.vars.size());
    int columns = 0;
    for (std::size_t k = 0; k < c.vars.size(); ++k) {
      const VariableState& v = variables_.at(c.vars[k]);
      c.column[k] = columns;
      columns += v.dim;
      if (v.reduced >= 0) continue;
      if (c.landmark >= 0) {
        throw std::invalid_argument("incremental solver: residual " + std::to_string(id) +
                                    " couples two landmarks (not block-diagonal)");
      }
      c.landmark = c.vars[k];
      landmarks_.at(c.landmark).residuals.push_back(id);
    }
  }
  if (!linearizer_.linearize(problem, r)) {
    c.rows = 0;
    return;
  }
  const int m = linearizer_.dim();
  c.rows = m;
  c.r.assign(linearizer_.residual(), linearizer_.residual() + m);
  std::size_t columns = 0;
  for (std::size_t k = 0; k < c.vars.size(); ++k) columns += variables_.at(c.vars[k]).dim;
  c.J.resize(columns * m);
  // Linearized at the estimate x = theta [+] delta (the variables' values), the model r(x) + J (d - delta) in
  // the offset d from theta: its residual at d = 0 is r(x) - J delta. At theta itself (the other variables' theta,
  // up to the threshold from their estimates) a weakly determined landmark's residuals would be those of poses
  // it does not fit, and relinearizing it there again and again diverges (docs/batch.md).
  Eigen::Map<Eigen::VectorXd> shifted(c.r.data(), m);
  for (std::size_t k = 0; k < c.vars.size(); ++k) {
    const VariableState& v = variables_.at(c.vars[k]);
    double* J = c.J.data() + static_cast<std::size_t>(m) * c.column[k];
    std::copy_n(linearizer_.jacobian(static_cast<int>(k)), static_cast<std::size_t>(m) * v.dim, J);
    if (v.max_offset() > 0.0) {
      shifted.noalias() -= ConstMap(J, m, v.dim) * Eigen::Map<const Eigen::VectorXd>(v.delta.data(), v.dim);
    }
  }
}

int IncrementalSolver::block_of_column(int c) const {
  return static_cast<int>(std::upper_bound(columns_.begin(), columns_.end(), c,
                                           [](int x, const Column& col) { return x < col.offset; }) -
                          columns_.begin()) - 1;
}

void IncrementalSolver::assemble_tail(int c0) {
  // Columns [c0, n) of H's upper triangle, rows in increasing order (each block column's entries are by row).
  const int first_block = std::max(block_of_column(c0), 0);
  std::size_t nnz = 0;
  for (std::size_t J = static_cast<std::size_t>(first_block); J < columns_.size(); ++J) {
    const Column& col = columns_[J];
    for (int j = std::max(c0, col.offset); j < col.offset + col.dim; ++j) {
      for (const Entry& e : col.entries) {
        nnz += static_cast<std::size_t>(e.row) == J ? j - col.offset + 1 : columns_[e.row].dim;
      }
    }
  }
  tail_.resize(n_, n_ - c0);
  tail_.resizeNonZeros(static_cast<Eigen::Index>(nnz));
  int* outer = tail_.outerIndexPtr();
  int* inner = tail_.innerIndexPtr();
  double* values = tail_.valuePtr();
  std::size_t at = 0;
  for (std::size_t J = static_cast<std::size_t>(first_block); J < columns_.size(); ++J) {
    const Column& col = columns_[J];
    for (int j = std::max(c0, col.offset); j < col.offset + col.dim; ++j) {
      outer[j - c0] = static_cast<int>(at);
      const int local = j - col.offset;
      for (const Entry& e : col.entries) {
        const Column& row = columns_[e.row];
        const int rows = static_cast<std::size_t>(e.row) == J ? local + 1 : row.dim;
        const double* src = pool_.data() + e.offset + static_cast<std::size_t>(local) * row.dim;
        for (int i = 0; i < rows; ++i, ++at) {
          inner[at] = row.offset + i;
          values[at] = src[i];
        }
      }
    }
  }
  outer[n_ - c0] = static_cast<int>(at);
}

IncrementalStepStats IncrementalSolver::step(cost::Problem& problem, const IncrementalOptions& options) {
  // Only a re-solve of the kept system may linearize without the kept-back estimates written.
  if (deferred_ && (!options.resolve || !valid_ || problem.instance_id() != problem_id_)) finish(problem);
  if (!valid_ || problem.instance_id() != problem_id_ || !problem.recording_removals()) start(problem);
  rank_tolerance_ = options.rank_tolerance;
  threshold_ = options.relinearize_threshold;
  undetermined_.clear();
  IncrementalStepStats stats;
  try {
    problem.drain_removed_residuals(removed_);
    // New residuals (ids only grow) and their new variables; changed ones; those of relinearized variables.
    todo_.clear();
    const auto& all = problem.residuals();
    for (auto it = all.lower_bound(next_new_); it != all.end(); ++it) {
      for (cost::VariableId v : it->second.variables) register_variable(problem, v);
      todo_.push_back(it->first);
    }
    if (!all.empty()) next_new_ = std::max(next_new_, all.rbegin()->first + 1);
    for (cost::ResidualId rid : changed_) {
      if (cache_.count(rid) && problem.has_residual(rid)) todo_.push_back(rid);
    }
    changed_.clear();
    relinearize_over_threshold(problem, options, stats);
    std::sort(todo_.begin(), todo_.end());
    todo_.erase(std::unique(todo_.begin(), todo_.end()), todo_.end());

    // Take out what changes: the old terms of relinearized and removed residuals, and the whole Schur
    // complement of every landmark one of them touches.
    dirty_landmarks_.clear();
    auto take_out = [&](cost::ResidualId rid) {
      const auto it = cache_.find(rid);
      if (it == cache_.end()) return false;
      if (it->second.landmark >= 0) {
        dirty_landmarks_.push_back(it->second.landmark);
      } else if (it->second.in_system) {
        add_reduced_terms(it->second, -1.0);
        it->second.in_system = false;
      }
      return true;
    };
    for (cost::ResidualId rid : removed_) take_out(rid);
    for (cost::ResidualId rid : todo_) {
      if (take_out(rid)) continue;
      for (cost::VariableId v : problem.residual(rid).variables) {
        if (variables_.at(v).reduced < 0) dirty_landmarks_.push_back(v);
      }
    }
    std::sort(dirty_landmarks_.begin(), dirty_landmarks_.end());
    dirty_landmarks_.erase(std::unique(dirty_landmarks_.begin(), dirty_landmarks_.end()), dirty_landmarks_.end());
    stats.landmarks_updated = static_cast<int>(dirty_landmarks_.size());
    if (deferred_) write_deferred_inputs(problem);
    for (cost::VariableId lid : dirty_landmarks_) add_landmark(lid, landmarks_.at(lid), -1.0);
    for (cost::ResidualId rid : removed_) {
      const auto it = cache_.find(rid);
      if (it == cache_.end()) continue;
      for (cost::VariableId v : it->second.vars) {
        // A state that left the problem would leave its columns without residuals: start afresh.
        if (variables_.at(v).reduced >= 0 && !problem.has_variable(v)) {
          if (deferred_) finish(problem);
          valid_ = false;
          return step(problem, options);
        }
      }
      if (it->second.landmark >= 0) {
        auto& list = landmarks_.at(it->second.landmark).residuals;
        list.erase(std::find(list.begin(), list.end(), rid));
      }
      cache_.erase(it);
    }
    for (cost::VariableId lid : dirty_landmarks_) {
      if (problem.has_variable(lid)) continue;
      landmarks_.erase(lid);
      variables_.erase(lid);
    }

    // Every landmark whose Schur complement is rebuilt is relinearized with all its views: a landmark's residuals
    // then share its linearization point (docs/batch.md, "One linearization point per landmark").
    for (cost::VariableId lid : dirty_landmarks_) {
      const auto it = landmarks_.find(lid);
      if (it == landmarks_.end()) continue;
      variables_.at(lid).relinearize();
      todo_.insert(todo_.end(), it->second.residuals.begin(), it->second.residuals.end());
    }
    std::sort(todo_.begin(), todo_.end());
    todo_.erase(std::unique(todo_.begin(), todo_.end()), todo_.end());
    for (cost::ResidualId rid : todo_) linearize(problem, rid);
    stats.linearized = static_cast<int>(todo_.size());
    for (cost::ResidualId rid : todo_) {
      CachedResidual& c = cache_.at(rid);
      if (c.landmark >= 0) continue;
      add_reduced_terms(c, 1.0);
      c.in_system = true;
    }
    for (cost::VariableId lid : dirty_landmarks_) {
      const auto it = landmarks_.find(lid);
      if (it != landmarks_.end()) add_landmark(lid, it->second, 1.0);
    }
    // A landmark whose block is singular is out of the system, which stays consistent: the caller drops it
    // and steps again (the changed columns are still to be refactorized then).
    if (!undetermined_.empty()) throw UndeterminedLandmarks{};

    // Refactorize from the first changed column's panel; forward substitution from there, back substitution all.
    const int c0 = first_changed_ == kUnchanged && factor_.refactor_start(n_) == n_
                       ? n_
                       : factor_.refactor_start(std::min(first_changed_, n_));
    // A kept-back back substitution runs on the panels it was stopped on.
    if (factor_.unsolved_rows() > c0) complete_back_substitution();
    assemble_tail(c0);
    if (!factor_.compute_tail(tail_, c0, options.rank_tolerance)) {
      std::vector<cost::VariableId> owners;
      for (int i : factor_.failed_pivots()) {
        const cost::VariableId id = columns_[block_of_column(i)].id;
        if (owners.empty() || owners.back() != id) owners.push_back(id);
      }
      throw RankDeficientError("Gauss-Newton reduced system (incremental envelope Cholesky)", owners);
    }
    first_changed_ = kUnchanged;
    const double tolerance = options.estimate_tolerance * options.relinearize_threshold;
    const bool tail_only = options.defer_estimates && !options.resolve;
    // Deferring, the back substitution stops above the tail's first state: nothing written now needs more.
    const int stop_row = tail_only && c0 < n_ ? columns_[block_of_column(c0)].offset : 0;
    const int first_solved = factor_.solve_tail(g_, c0, tolerance, x_, stop_row);
    stats.refactored_columns = n_ - c0;
    stats.refactored_flops = factor_.tail_flops();
    stats.solved_rows = n_ - first_solved;
    stats.columns = n_;
    // Only a deferring first step leaves rows without their correction (a re-solve that changed nothing carries none).
    if (!tail_only && factor_.back_substitution_pending()) complete_back_substitution();
    if (!options.resolve) tail_column_ = c0;
    // A re-solve also writes what the first step kept back (its solution, corrected by this step).
    apply(problem, deferred_ ? std::min(first_solved, deferred_from_) : first_solved, tolerance, tail_only);
    if (!options.resolve) tail_landmarks_.swap(rebuilt_);  // sorted by apply()
    rebuilt_.clear();
    deferred_ = tail_only;
    deferred_from_ = first_solved;
  } catch (const UndeterminedLandmarks&) {
    throw RankDeficientError("landmark elimination (Schur complement)", undetermined_);
  } catch (...) {
    valid_ = false;
    throw;
  }
  problem_id_ = problem.instance_id();
  version_ = problem.structure_version();
  return stats;
}

void IncrementalSolver::relinearize_over_threshold(const cost::Problem& problem, const IncrementalOptions& options,
                                                   IncrementalStepStats& stats) {
  // An offset changes only when its estimate is written (stage) or relinearized, so the variables stage() listed
  // are all those above the threshold: no walk over every variable.
  std::size_t kept = 0;
  for (const cost::VariableId id : over_threshold_) {
    const auto it = variables_.find(id);
    if (it == variables_.end()) continue;
    VariableState& s = it->second;
    if (!s.listed) continue;  // listed twice (removed and added again): handled by its first entry
    if (!(s.max_offset() > options.relinearize_threshold) || !problem.has_variable(id)) {
      s.listed = false;
      continue;
    }
    if (options.resolve && !in_tail(id, s)) {
      over_threshold_[kept++] = id;  // at the next frame's first step
      continue;
    }
    s.listed = false;
    s.relinearize();
    const cost::Variable& v = problem.variable(id);
    ++(s.reduced >= 0 ? stats.relinearized_states : stats.relinearized_landmarks);
    todo_.insert(todo_.end(), v.residuals.begin(), v.residuals.end());
  }
  over_threshold_.resize(kept);
}

bool IncrementalSolver::in_tail(cost::VariableId id, const VariableState& s) const {
  return s.reduced >= 0 ? columns_[s.reduced].offset + s.dim > tail_column_
                        : std::binary_search(tail_landmarks_.begin(), tail_landmarks_.end(), id);
}

bool IncrementalSolver::deferred(cost::VariableId id, const VariableState& s) const {
  if (!deferred_ || in_tail(id, s)) return false;
  if (s.reduced >= 0) return columns_[s.reduced].offset + s.dim > deferred_from_;
  const auto it = landmarks_.find(id);
  return it != landmarks_.end() && it->second.in_system && it->second.reach > deferred_from_;
}

void IncrementalSolver::write_deferred_inputs(cost::Problem& problem) {
  // What the re-solve linearizes: todo_'s residuals, and every view of a landmark it rebuilds. Their variables'
  // estimates must be the first step's solution, as a step that wrote everything would have left them; a
  // landmark's from its system before it is rebuilt.
  inputs_.clear();
  for (cost::ResidualId rid : todo_) {
    const auto& vars = problem.residual(rid).variables;
    inputs_.insert(inputs_.end(), vars.begin(), vars.end());
  }
  for (cost::VariableId lid : dirty_landmarks_) {
    const auto it = landmarks_.find(lid);
    if (it == landmarks_.end() || !problem.has_variable(lid)) continue;
    inputs_.push_back(lid);
    for (cost::ResidualId rid : it->second.residuals) {
      const auto& vars = cache_.at(rid).vars;
      inputs_.insert(inputs_.end(), vars.begin(), vars.end());
    }
  }
  std::sort(inputs_.begin(), inputs_.end());
  inputs_.erase(std::unique(inputs_.begin(), inputs_.end()), inputs_.end());
  if (factor_.back_substitution_pending()) {
    // Any estimate outside the tail may be one the stopped back substitution has still to correct.
    const bool outside = std::any_of(inputs_.begin(), inputs_.end(), [&](cost::VariableId id) {
      const auto it = variables_.find(id);
      return it != variables_.end() && !in_tail(id, it->second);
    });
    if (outside) complete_back_substitution();
  }
  written_ids_.clear();
  written_values_.clear();
  for (cost::VariableId id : inputs_) {
    const auto it = variables_.find(id);
    if (it == variables_.end() || !problem.has_variable(id) || !deferred(id, it->second)) continue;
    if (it->second.reduced >= 0) {
      stage_state(columns_[it->second.reduced], 0.0);
    } else {
      stage_landmark(id, landmarks_.at(id), 0.0);
    }
  }
  commit_staged(problem);
}

void IncrementalSolver::complete_back_substitution() {
  deferred_from_ = std::min(deferred_from_, factor_.finish_back_substitution(x_));
}

void IncrementalSolver::finish(cost::Problem& problem) {
  if (!deferred_) return;
  complete_back_substitution();
  written_ids_.clear();
  written_values_.clear();
  if (problem.instance_id() == problem_id_) {
    // Everything outside the tail from the first solved column on, but a landmark rebuilt since (by a re-solve
    // that failed): write_deferred_inputs() wrote it from the first step's system, which it no longer holds.
    std::sort(rebuilt_.begin(), rebuilt_.end());
    const bool removed_since = problem.structure_version() != version_;
    for (Column& col : columns_) {
      if (!deferred(col.id, *col.state)) continue;
      if (removed_since && !problem.has_variable(col.id)) continue;
      stage_state(col, 0.0);
    }
    for (auto& [id, l] : landmarks_) {
      if (!deferred(id, *l.state) || std::binary_search(rebuilt_.begin(), rebuilt_.end(), id)) continue;
      if (removed_since && !problem.has_variable(id)) continue;
      stage_landmark(id, l, 0.0);
    }
    commit_staged(problem);
  }
  deferred_ = false;
}

void IncrementalSolver::apply(cost::Problem& problem, int first_solved, double tolerance, bool tail_only) {
  // d_r = -H^{-1} g; each landmark's d_l = -H_ll^{-1} (b_l + sum_a W_a^T d_a); x = theta [+] d. Columns before
  // first_solved kept their solution, and so did the landmarks coupled only to them whose system is the same.
  // The states (in the order of their columns) and the landmarks (by id) are written in one walk.
  written_ids_.clear();
  written_values_.clear();
  std::sort(rebuilt_.begin(), rebuilt_.end());
  rebuilt_.erase(std::unique(rebuilt_.begin(), rebuilt_.end()), rebuilt_.end());
  const int first = tail_only ? std::max(first_solved, tail_column_) : first_solved;
  for (Column& col : columns_) {
    if (col.offset + col.dim > first) stage_state(col, tolerance);
  }
  if (tail_only) {
    for (cost::VariableId id : rebuilt_) {
      const auto it = landmarks_.find(id);
      if (it != landmarks_.end() && it->second.in_system) stage_landmark(id, it->second, tolerance);
    }
  } else {
    for (auto& [id, l] : landmarks_) {
      if (!l.in_system) continue;
      if (l.reach <= first_solved && !std::binary_search(rebuilt_.begin(), rebuilt_.end(), id)) continue;
      stage_landmark(id, l, tolerance);
    }
  }
  commit_staged(problem);
}

void IncrementalSolver::stage(cost::VariableId id, VariableState& s, const double* delta, double tolerance) {
  double moved = 0.0;
  for (int i = 0; i < s.dim; ++i) moved = std::max(moved, std::abs(delta[i] - s.delta[i]));
  if (!(moved > tolerance)) return;
  std::copy_n(delta, s.dim, s.delta.begin());
  const std::size_t at = written_values_.size();
  written_values_.resize(at + static_cast<std::size_t>(cost::storage_dim(s.kind)));
  cost::storage_plus(s.kind, s.chart, s.theta.data(), s.delta.data(), written_values_.data() + at);
  written_ids_.push_back(id);
  if (!s.listed && s.max_offset() > threshold_) {
    s.listed = true;
    over_threshold_.push_back(id);
  }
}

void IncrementalSolver::stage_state(const Column& col, double tolerance) {
  std::array<double, cost::kMaxTangentDim> delta;
  for (int i = 0; i < col.dim; ++i) delta[i] = -x_(col.offset + i);
  stage(col.id, *col.state, delta.data(), tolerance);
}

void IncrementalSolver::stage_landmark(cost::VariableId id, Landmark& l, double tolerance) {
  Vec3 rhs = l.b;
  for (const Coupling& c : l.couplings) {
    const Column& col = columns_[c.reduced];
    rhs.noalias() -= c.W.topRows(col.dim).transpose() * x_.segment(col.offset, col.dim);
  }
  const Vec3 d = -l.H_inv * rhs;
  stage(id, *l.state, d.data(), tolerance);
}

void IncrementalSolver::commit_staged(cost::Problem& problem) {
  // States are appended as they first appear, not always by id (a residual may name a later state first).
  if (!std::is_sorted(written_ids_.begin(), written_ids_.end())) {
    sorted_.clear();
    std::size_t at = 0;
    for (cost::VariableId id : written_ids_) {
      const int size = cost::storage_dim(variables_.at(id).kind);
      sorted_.push_back({id, at, size});
      at += static_cast<std::size_t>(size);
    }
    std::sort(sorted_.begin(), sorted_.end());
    sorted_values_.clear();
    for (std::size_t i = 0; i < sorted_.size(); ++i) {
      const auto [id, offset, size] = sorted_[i];
      written_ids_[i] = id;
      sorted_values_.insert(sorted_values_.end(), written_values_.begin() + static_cast<std::ptrdiff_t>(offset),
                            written_values_.begin() + static_cast<std::ptrdiff_t>(offset + size));
    }
    written_values_.swap(sorted_values_);
  }
  problem.set_values(written_ids_, written_values_);
}

Eigen::MatrixXd IncrementalSolver::covariance(const std::vector<cost::VariableId>& ids) const {
  std::vector<int> columns;
  for (cost::VariableId id : ids) {
    const VariableState& s = variables_.at(id);
    if (s.reduced < 0) throw std::invalid_argument("incremental solver: covariance of an eliminated landmark");
    for (int i = 0; i < s.dim; ++i) columns.push_back(columns_[s.reduced].offset + i);
  }
  return factor_.inverse_block(columns);
}

}  // namespace slamlens::solve
