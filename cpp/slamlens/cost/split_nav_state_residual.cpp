#include "slamlens/cost/split_nav_state_residual.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "slamlens/lie/so3.hpp"

namespace slamlens::cost {

namespace {

// NavState storage R (9), v (3), p (3); Pose storage R (9), p (3); Velocity storage v (3).
void compose_nav_state(const double* pose, const double* velocity, double* nav) {
  std::copy(pose, pose + 9, nav);
  std::copy(velocity, velocity + 3, nav + 9);
  std::copy(pose + 9, pose + 12, nav + 12);
}

void split_storage(const double* nav, double* pose, double* velocity) {
  std::copy(nav, nav + 9, pose);
  std::copy(nav + 12, nav + 15, pose + 9);
  std::copy(nav + 9, nav + 12, velocity);
}

// Tangent columns of the NavState (dtheta 0-2, dv 3-5, dp 6-8) in the split order: Pose (dtheta, dp), Velocity dv.
constexpr std::array<int, 9> kSplitOrder{0, 1, 2, 6, 7, 8, 3, 4, 5};

}  // namespace

SplitNavStateResidual::SplitNavStateResidual(std::unique_ptr<ResidualBlock> inner, int index)
    : inner_(std::move(inner)), index_(index) {
  if (!inner_) throw std::invalid_argument("SplitNavStateResidual: null residual block");
  if (index < 0 || index >= inner_->num_variables() || inner_->variable_kind(index) != VariableKind::NavState) {
    throw std::invalid_argument("SplitNavStateResidual: variable " + std::to_string(index) +
                                " of the block is not a NavState");
  }
  with_velocity_ = inner_->uses_velocity(index);
  const std::size_t n = static_cast<std::size_t>(inner_->num_variables());
  values_.resize(n);
  charts_.resize(n);
  jacobians_.resize(n);
  nav_jacobian_.resize(static_cast<std::size_t>(inner_->residual_dim()) * 9);
}

VariableKind SplitNavStateResidual::variable_kind(int k) const {
  if (k < index_) return inner_->variable_kind(k);
  if (k == index_) return VariableKind::Pose;
  if (!with_velocity_) return inner_->variable_kind(k);
  if (k == index_ + 1) return VariableKind::Velocity;
  return inner_->variable_kind(k - 1);
}

bool SplitNavStateResidual::uses_velocity(int k) const {
  if (k == index_ || (with_velocity_ && k == index_ + 1)) return false;  // Pose and Velocity are not NavStates
  return inner_->uses_velocity(k < index_ ? k : k - (with_velocity_ ? 1 : 0));
}

bool SplitNavStateResidual::evaluate(const double* const* values, const manifold::ChartKind* charts, double* residual,
                                     double* const* jacobians) const {
  const int n = inner_->num_variables();
  static constexpr double kUnusedVelocity[3] = {0.0, 0.0, 0.0};
  compose_nav_state(values[index_], with_velocity_ ? values[index_ + 1] : kUnusedVelocity, nav_.data());
  const bool want_nav = jacobians != nullptr && (jacobians[index_] != nullptr ||
                                                 (with_velocity_ && jacobians[index_ + 1] != nullptr));
  for (int k = 0; k < n; ++k) {
    if (k == index_) {
      values_[k] = nav_.data();
      charts_[k] = charts[index_];  // the Pose's traditional chart is the NavState's on (R, p)
      if (jacobians != nullptr) jacobians_[k] = want_nav ? nav_jacobian_.data() : nullptr;
    } else {
      values_[k] = values[outer(k)];
      charts_[k] = charts[outer(k)];
      if (jacobians != nullptr) jacobians_[k] = jacobians[outer(k)];
    }
  }
  if (!inner_->evaluate(values_.data(), charts_.data(), residual, jacobians == nullptr ? nullptr : jacobians_.data())) {
    return false;
  }
  if (want_nav) {
    const int m = inner_->residual_dim();
    const Eigen::Map<const Eigen::MatrixXd> J(nav_jacobian_.data(), m, 9);
    if (jacobians[index_] != nullptr) {
      Eigen::Map<Eigen::MatrixXd> Jp(jacobians[index_], m, 6);
      Jp.leftCols<3>() = J.leftCols<3>();
      Jp.rightCols<3>() = J.rightCols<3>();
      if (with_velocity_ && charts[index_] == manifold::ChartKind::RightInvariant) {
        // Turning the pose by dtheta at a fixed velocity v moves the NavState's xi_v by hat(v) dtheta.
        const Eigen::Map<const Eigen::Vector3d> v(values[index_ + 1]);
        Jp.leftCols<3>() += J.middleCols<3>(3) * so3::hat(v);
      }
    }
    if (with_velocity_ && jacobians[index_ + 1] != nullptr) {
      Eigen::Map<Eigen::MatrixXd>(jacobians[index_ + 1], m, 3) = J.middleCols<3>(3);
    }
  }
  return true;
}

std::unique_ptr<LinearPriorResidual> split_linear_prior(const LinearPriorResidual& prior, int index) {
  const int n = prior.num_variables();
  if (index < 0 || index >= n || prior.variable_kind(index) != VariableKind::NavState) {
    throw std::invalid_argument("split_linear_prior: variable " + std::to_string(index) + " is not a NavState");
  }
  std::vector<VariableKind> kinds;
  std::vector<std::vector<double>> x_star;
  for (int k = 0; k < n; ++k) {
    const std::vector<double>& x = prior.linearization_point()[k];
    if (k != index) {
      kinds.push_back(prior.variable_kind(k));
      x_star.push_back(x);
      continue;
    }
    std::vector<double> pose(12), velocity(3);
    split_storage(x.data(), pose.data(), velocity.data());
    kinds.push_back(VariableKind::Pose);
    kinds.push_back(VariableKind::Velocity);
    x_star.push_back(std::move(pose));
    x_star.push_back(std::move(velocity));
  }
  // The NavState's 9 columns keep their place in the stacked tangent, reordered (dtheta, dp, dv): the columns
  // before and after it do not move.
  const int dim = static_cast<int>(prior.sqrt_information().cols());
  const int offset = prior.column_offset(index);
  Eigen::VectorXi perm(dim);  // new column c takes old column perm(c)
  for (int c = 0; c < dim; ++c) perm(c) = c;
  for (int c = 0; c < 9; ++c) perm(offset + c) = offset + kSplitOrder[c];
  Eigen::MatrixXd R(prior.sqrt_information().rows(), dim), info(dim, dim);
  for (int c = 0; c < dim; ++c) R.col(c) = prior.sqrt_information().col(perm(c));
  for (int c = 0; c < dim; ++c) {
    for (int r = 0; r < dim; ++r) info(r, c) = prior.information()(perm(r), perm(c));
  }
  auto split = std::make_unique<LinearPriorResidual>(std::move(kinds), std::move(x_star), std::move(R), prior.r0(),
                                                     std::move(info));
  split->set_fixed_jacobian(prior.fixed_jacobian());
  return split;
}

std::vector<ResidualId> split_nav_state(Problem& problem, VariableId nav, VariableId pose, VariableId velocity) {
  const Variable& x = problem.variable(nav);
  if (x.kind != VariableKind::NavState) {
    throw std::invalid_argument("split_nav_state: variable " + std::to_string(nav) + " is a " + to_string(x.kind) +
                                ", not a nav_state");
  }
  double p[12], v[3];
  split_storage(x.value.data(), p, v);
  const manifold::ChartKind chart = x.chart;
  const bool fixed = x.fixed, has_first_estimate = x.has_first_estimate;
  double p0[12], v0[3];
  if (has_first_estimate) split_storage(x.first_estimate.data(), p0, v0);
  const std::vector<ResidualId> touching = x.residuals;

  problem.add_variable(pose, VariableKind::Pose, chart, p, fixed);
  problem.add_variable(velocity, VariableKind::Velocity, manifold::ChartKind::TraditionalGlobal, v, fixed);
  if (has_first_estimate) {
    problem.set_first_estimate(pose, p0);
    problem.set_first_estimate(velocity, v0);
  }
  std::vector<ResidualId> added;
  for (ResidualId id : touching) {
    Residual r = problem.take_residual(id);
    const int k = static_cast<int>(std::find(r.variables.begin(), r.variables.end(), nav) - r.variables.begin());
    std::vector<VariableId> ids = r.variables;
    ids[k] = pose;
    std::unique_ptr<ResidualBlock> block;
    const auto* prior = dynamic_cast<const LinearPriorResidual*>(r.block.get());
    if (prior != nullptr && chart != manifold::ChartKind::RightInvariant) {
      block = split_linear_prior(*prior, k);
    } else {
      block = std::make_unique<SplitNavStateResidual>(std::move(r.block), k);
    }
    if (block->num_variables() > static_cast<int>(ids.size())) ids.insert(ids.begin() + k + 1, velocity);
    added.push_back(problem.add_residual(std::move(block), std::move(ids), r.loss));
  }
  problem.remove_variable(nav);
  return added;
}

}  // namespace slamlens::cost
