#pragma once
// The running cost c(x) = sum_i rho_i(||r_i(x)||^2) of P1 eq. (4): variables (id, kind, chart, value, fixed flag,
// optional first estimate for first-estimate Jacobians) and the residual blocks over them.
// Adding and removing is O(log n + degree): windows slide every frame. A variable can only be removed once no
// residual touches it (remove or marginalize those first).
#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <vector>

#include "slamlens/cost/loss_function.hpp"
#include "slamlens/cost/residual_block.hpp"
#include "slamlens/cost/variable_kind.hpp"
#include "slamlens/manifold/chart_kind.hpp"

namespace slamlens::cost {

using VariableId = std::int64_t;
using ResidualId = std::int64_t;

constexpr int kMaxStorageDim = 15;
constexpr int kMaxTangentDim = 9;

struct Variable {
  VariableId id = 0;
  VariableKind kind = VariableKind::Point3;
  manifold::ChartKind chart = manifold::ChartKind::TraditionalGlobal;
  std::array<double, kMaxStorageDim> value{};
  bool fixed = false;
  // First-estimate Jacobians (FEJ): when set, every residual's Jacobian w.r.t. this variable is evaluated here,
  // while its residual value is evaluated at `value`.
  bool has_first_estimate = false;
  std::array<double, kMaxStorageDim> first_estimate{};
  std::vector<ResidualId> residuals;  // the residuals touching this variable

  int storage() const { return storage_dim(kind); }
  int tangent() const { return tangent_dim(kind); }
};

struct Residual {
  ResidualId id = 0;
  std::unique_ptr<ResidualBlock> block;
  std::vector<VariableId> variables;  // in the block's variable order
  LossFunction loss;
};

class Problem {
 public:
  Problem() = default;
  Problem(const Problem&) = delete;  // owns its residual blocks
  Problem& operator=(const Problem&) = delete;
  // A moved-from Problem is empty and gets a fresh instance id, so no solver cache can mistake it for the old one.
  Problem(Problem&& other) noexcept { *this = std::move(other); }
  Problem& operator=(Problem&& other) noexcept;

  // Throws if the id exists or the value has the wrong size (storage_dim(kind) numbers are read).
  void add_variable(VariableId id, VariableKind kind, manifold::ChartKind chart, const double* value,
                    bool fixed = false);
  // Throws if residuals still touch the variable.
  void remove_variable(VariableId id);
  bool has_variable(VariableId id) const { return variables_.count(id) != 0; }
  const Variable& variable(VariableId id) const;
  void set_value(VariableId id, const double* value);
  // set_value for many variables in one walk over them: `ids` strictly increasing, `values` their storage packed
  // in that order (a solver that writes most of a large problem's estimates at every step).
  void set_values(const std::vector<VariableId>& ids, const std::vector<double>& values);
  void set_fixed(VariableId id, bool fixed);
  void set_first_estimate(VariableId id, const double* value);
  void clear_first_estimate(VariableId id);

  // Checks that the ids exist and that their kinds match the block's; returns the new residual's id.
  ResidualId add_residual(std::unique_ptr<ResidualBlock> block, std::vector<VariableId> variables,
                          LossFunction loss = {});
  void remove_residual(ResidualId id);
  // Removes the residual and hands back its block, variables and loss (to re-express it, e.g. through
  // split_nav_state_residual.hpp, and add it again).
  Residual take_residual(ResidualId id);
  bool has_residual(ResidualId id) const { return residuals_.count(id) != 0; }
  // Opt-in record of the residuals removed (remove_residual, take_residual) since the last drain, for a solver
  // that keeps per-residual state between calls (solve/incremental_solver.hpp): it drains the record instead of
  // looking up every residual it holds. Off by default (the record would grow unread).
  void record_removals(bool on) {
    recording_removals_ = on;
    removed_.clear();
  }
  bool recording_removals() const { return recording_removals_; }
  // Moves the recorded ids into `out` (cleared first) and empties the record.
  void drain_removed_residuals(std::vector<ResidualId>& out) {
    out.clear();
    out.swap(removed_);
  }
  const Residual& residual(ResidualId id) const;

  const std::map<VariableId, Variable>& variables() const { return variables_; }
  const std::map<ResidualId, Residual>& residuals() const { return residuals_; }
  std::size_t num_variables() const { return variables_.size(); }
  std::size_t num_residuals() const { return residuals_.size(); }

  // c(x) = sum rho(||r||^2) at the current values; residuals that cannot be evaluated (evaluate() false) add 0.
  double cost() const;
  // Cost of the given residuals only.
  double cost(const std::vector<ResidualId>& ids) const;
  // ||r||^2 of one residual at the current values (whitened, before its robust loss); 0 if it cannot be evaluated.
  double squared_norm(ResidualId id) const;
  // Residuals touching any of the ids, each once, in increasing id order.
  std::vector<ResidualId> residuals_touching(const std::vector<VariableId>& ids) const;

  // Incremented whenever variables or residuals are added or removed, or a variable is (un)fixed:
  // solvers rebuild their block structure only when it changes.
  std::uint64_t structure_version() const { return structure_version_; }
  // Unique per Problem object (never reused), so caches keyed on (instance, version) cannot go stale.
  std::uint64_t instance_id() const { return instance_id_; }

 private:
  Variable& mutable_variable(VariableId id);
  double residual_cost(const Residual& r) const;
  double residual_squared_norm(const Residual& r) const;

  std::map<VariableId, Variable> variables_;
  std::map<ResidualId, Residual> residuals_;
  ResidualId next_residual_id_ = 0;
  std::uint64_t structure_version_ = 0;
  bool recording_removals_ = false;
  std::vector<ResidualId> removed_;
  std::uint64_t instance_id_ = next_instance_id();
  static std::uint64_t next_instance_id();
  mutable std::vector<double> scratch_residual_;
  mutable std::vector<const double*> scratch_values_;
  mutable std::vector<manifold::ChartKind> scratch_charts_;
};

}  // namespace slamlens::cost
