#include "slamlens/cost/problem.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <stdexcept>
#include <string>

namespace slamlens::cost {

namespace {

void check_finite(const double* value, int n, VariableId id, const char* what) {
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(value[i])) {
      throw std::invalid_argument(std::string(what) + " of variable " + std::to_string(id) + " has a non-finite entry " +
                                  std::to_string(i));
    }
  }
}

}  // namespace

std::uint64_t Problem::next_instance_id() {
  static std::atomic<std::uint64_t> counter{0};
  return ++counter;
}

Problem& Problem::operator=(Problem&& other) noexcept {
  variables_ = std::move(other.variables_);
  residuals_ = std::move(other.residuals_);
  next_residual_id_ = other.next_residual_id_;
  structure_version_ = other.structure_version_;
  recording_removals_ = other.recording_removals_;
  removed_ = std::move(other.removed_);
  instance_id_ = other.instance_id_;
  other.variables_.clear();
  other.residuals_.clear();
  other.instance_id_ = next_instance_id();
  return *this;
}

void Problem::add_variable(VariableId id, VariableKind kind, manifold::ChartKind chart, const double* value,
                           bool fixed) {
  if (has_variable(id)) throw std::invalid_argument("variable " + std::to_string(id) + " already exists");
  Variable v;
  v.id = id;
  v.kind = kind;
  v.chart = chart;
  v.fixed = fixed;
  check_finite(value, storage_dim(kind), id, "value");
  std::copy(value, value + storage_dim(kind), v.value.begin());
  variables_.emplace(id, std::move(v));
  ++structure_version_;
}

void Problem::remove_variable(VariableId id) {
  const Variable& v = variable(id);
  if (!v.residuals.empty()) {
    throw std::logic_error("cannot remove variable " + std::to_string(id) + ": " + std::to_string(v.residuals.size()) +
                           " residuals still touch it (remove or marginalize them first)");
  }
  variables_.erase(id);
  ++structure_version_;
}

const Variable& Problem::variable(VariableId id) const {
  const auto it = variables_.find(id);
  if (it == variables_.end()) throw std::out_of_range("no variable with id " + std::to_string(id));
  return it->second;
}

Variable& Problem::mutable_variable(VariableId id) { return const_cast<Variable&>(variable(id)); }

void Problem::set_value(VariableId id, const double* value) {
  Variable& v = mutable_variable(id);
  check_finite(value, v.storage(), id, "value");
  std::copy(value, value + v.storage(), v.value.begin());
}

void Problem::set_values(const std::vector<VariableId>& ids, const std::vector<double>& values) {
  auto it = variables_.begin();
  std::size_t at = 0;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (i > 0 && ids[i] <= ids[i - 1]) throw std::invalid_argument("set_values: ids not strictly increasing");
    // The next variable when the ids are consecutive ones of the problem, a search otherwise.
    if (it != variables_.end() && it->first != ids[i]) ++it;
    if (it == variables_.end() || it->first != ids[i]) it = variables_.find(ids[i]);
    if (it == variables_.end()) throw std::out_of_range("no variable with id " + std::to_string(ids[i]));
    Variable& v = it->second;
    if (at + v.storage() > values.size()) throw std::invalid_argument("set_values: fewer values than the ids need");
    check_finite(values.data() + at, v.storage(), v.id, "value");
    std::copy_n(values.data() + at, v.storage(), v.value.begin());
    at += v.storage();
  }
  if (at != values.size()) throw std::invalid_argument("set_values: more values than the ids need");
}

void Problem::set_fixed(VariableId id, bool fixed) {
  Variable& v = mutable_variable(id);
  if (v.fixed != fixed) ++structure_version_;
  v.fixed = fixed;
}

void Problem::set_first_estimate(VariableId id, const double* value) {
  Variable& v = mutable_variable(id);
  check_finite(value, v.storage(), id, "first estimate");
  std::copy(value, value + v.storage(), v.first_estimate.begin());
  v.has_first_estimate = true;
}

void Problem::clear_first_estimate(VariableId id) { mutable_variable(id).has_first_estimate = false; }

ResidualId Problem::add_residual(std::unique_ptr<ResidualBlock> block, std::vector<VariableId> variables,
                                 LossFunction loss) {
  if (!block) throw std::invalid_argument("add_residual: null residual block");
  if (static_cast<int>(variables.size()) != block->num_variables()) {
    throw std::invalid_argument("add_residual: the block takes " + std::to_string(block->num_variables()) +
                                " variables, got " + std::to_string(variables.size()) + " ids");
  }
  for (std::size_t k = 0; k < variables.size(); ++k) {
    const Variable& v = variable(variables[k]);
    if (v.kind != block->variable_kind(static_cast<int>(k))) {
      throw std::invalid_argument("add_residual: variable " + std::to_string(v.id) + " is a " + to_string(v.kind) +
                                  " but the block expects a " + to_string(block->variable_kind(static_cast<int>(k))) +
                                  " at position " + std::to_string(k));
    }
    if (std::count(variables.begin(), variables.end(), variables[k]) > 1) {
      throw std::invalid_argument("add_residual: variable " + std::to_string(v.id) + " appears twice");
    }
  }
  const ResidualId id = next_residual_id_++;
  for (VariableId vid : variables) mutable_variable(vid).residuals.push_back(id);
  Residual r;
  r.id = id;
  r.block = std::move(block);
  r.variables = std::move(variables);
  r.loss = loss;
  residuals_.emplace(id, std::move(r));
  ++structure_version_;
  return id;
}

void Problem::remove_residual(ResidualId id) {
  const Residual& r = residual(id);
  for (VariableId vid : r.variables) {
    auto& list = mutable_variable(vid).residuals;
    list.erase(std::find(list.begin(), list.end(), id));
  }
  residuals_.erase(id);
  if (recording_removals_) removed_.push_back(id);
  ++structure_version_;
}

Residual Problem::take_residual(ResidualId id) {
  residual(id);  // throws for an unknown id
  Residual taken = std::move(residuals_.at(id));
  residuals_.erase(id);
  if (recording_removals_) removed_.push_back(id);
  for (VariableId vid : taken.variables) {
    auto& list = mutable_variable(vid).residuals;
    list.erase(std::find(list.begin(), list.end(), id));
  }
  ++structure_version_;
  return taken;
}

const Residual& Problem::residual(ResidualId id) const {
  const auto it = residuals_.find(id);
  if (it == residuals_.end()) throw std::out_of_range("no residual with id " + std::to_string(id));
  return it->second;
}

double Problem::squared_norm(ResidualId id) const { return residual_squared_norm(residual(id)); }

double Problem::residual_cost(const Residual& r) const { return r.loss.rho(residual_squared_norm(r)); }

double Problem::residual_squared_norm(const Residual& r) const {
  const std::size_t n = r.variables.size();
  scratch_values_.resize(n);
  scratch_charts_.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const Variable& v = variables_.at(r.variables[k]);
    scratch_values_[k] = v.value.data();
    scratch_charts_[k] = v.chart;
  }
  scratch_residual_.resize(std::max<std::size_t>(scratch_residual_.size(), r.block->residual_dim()));
  if (!r.block->evaluate(scratch_values_.data(), scratch_charts_.data(), scratch_residual_.data(), nullptr)) return 0.0;
  double s = 0.0;
  for (int i = 0; i < r.block->residual_dim(); ++i) s += scratch_residual_[i] * scratch_residual_[i];
  return s;
}

double Problem::cost() const {
  double c = 0.0;
  for (const auto& [id, r] : residuals_) c += residual_cost(r);
  return c;
}

double Problem::cost(const std::vector<ResidualId>& ids) const {
  double c = 0.0;
  for (ResidualId id : ids) c += residual_cost(residual(id));
  return c;
}

std::vector<ResidualId> Problem::residuals_touching(const std::vector<VariableId>& ids) const {
  std::vector<ResidualId> out;
  for (VariableId id : ids) {
    const Variable& v = variable(id);
    out.insert(out.end(), v.residuals.begin(), v.residuals.end());
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

}  // namespace slamlens::cost
