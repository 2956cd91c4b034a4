#include "slamlens/cost/linear_prior.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "slamlens/cost/variable_chart.hpp"

namespace slamlens::cost {

LinearPriorResidual::LinearPriorResidual(std::vector<VariableKind> kinds,
                                         std::vector<std::vector<double>> linearization_point, Eigen::MatrixXd R,
                                         Eigen::VectorXd r0, Eigen::MatrixXd information)
    : kinds_(std::move(kinds)),
      x_star_(std::move(linearization_point)),
      R_(std::move(R)),
      r0_(std::move(r0)),
      information_(std::move(information)) {
  if (kinds_.size() != x_star_.size()) {
    throw std::invalid_argument("linear prior: " + std::to_string(kinds_.size()) + " variables but " +
                                std::to_string(x_star_.size()) + " linearization points");
  }
  int cols = 0;
  for (std::size_t k = 0; k < kinds_.size(); ++k) {
    if (static_cast<int>(x_star_[k].size()) != storage_dim(kinds_[k])) {
      throw std::invalid_argument("linear prior: linearization point of variable " + std::to_string(k) + " has " +
                                  std::to_string(x_star_[k].size()) + " numbers, expected " +
                                  std::to_string(storage_dim(kinds_[k])));
    }
    offsets_.push_back(cols);
    cols += tangent_dim(kinds_[k]);
  }
  if (R_.cols() != cols) {
    throw std::invalid_argument("linear prior: R has " + std::to_string(R_.cols()) + " columns, expected " +
                                std::to_string(cols) + " (sum of the variables' tangent dimensions)");
  }
  if (r0_.size() != R_.rows()) {
    throw std::invalid_argument("linear prior: r0 has " + std::to_string(r0_.size()) + " entries, R has " +
                                std::to_string(R_.rows()) + " rows");
  }
  if (!R_.allFinite() || !r0_.allFinite()) throw std::invalid_argument("linear prior: R or r0 is not finite");
  if (information_.size() == 0) {
    information_.setZero(cols, cols);
    information_.selfadjointView<Eigen::Upper>().rankUpdate(R_.transpose());
    information_.triangularView<Eigen::StrictlyLower>() = information_.transpose();
  } else if (information_.rows() != cols || information_.cols() != cols || !information_.allFinite()) {
    throw std::invalid_argument("linear prior: the given information R^T R is not a finite " + std::to_string(cols) +
                                " x " + std::to_string(cols) + " matrix");
  }
  delta_.resize(cols);
}

void LinearPriorResidual::minus(const double* const* values, const manifold::ChartKind* charts, double* delta) const {
  for (std::size_t k = 0; k < kinds_.size(); ++k) {
    storage_minus(kinds_[k], charts[k], values[k], x_star_[k].data(), delta + offsets_[k]);
  }
}

bool LinearPriorResidual::chart_jacobian(int k, const double* value, manifold::ChartKind chart, double* D) const {
  const VariableKind kind = kinds_[k];
  const bool vector_kind = kind != VariableKind::NavState && kind != VariableKind::Pose;
  if (vector_kind || std::equal(value, value + storage_dim(kind), x_star_[k].data())) return false;
  storage_minus_jacobian(kind, chart, value, x_star_[k].data(), D);
  return true;
}

bool LinearPriorResidual::evaluate(const double* const* values, const manifold::ChartKind* charts, double* residual,
                                   double* const* jacobians) const {
  minus(values, charts, delta_.data());
  Eigen::Map<Eigen::VectorXd> r(residual, R_.rows());
  r.noalias() = R_ * delta_;
  r += r0_;
  if (jacobians == nullptr) return true;
  for (std::size_t k = 0; k < kinds_.size(); ++k) {
    if (jacobians[k] == nullptr) continue;
    const int d = tangent_dim(kinds_[k]);
    Eigen::Map<Eigen::MatrixXd> J(jacobians[k], R_.rows(), d);
    storage_minus_jacobian(kinds_[k], charts[k], values[k], x_star_[k].data(), D_);
    J.noalias() = R_.middleCols(offsets_[k], d) * Eigen::Map<const Eigen::MatrixXd>(D_, d, d);
  }
  return true;
}

std::unique_ptr<LinearPriorResidual> make_prior(VariableKind kind, const double* mean, const Eigen::MatrixXd& S) {
  if (S.cols() != tangent_dim(kind)) {
    throw std::invalid_argument("prior: sqrt information has " + std::to_string(S.cols()) + " columns, expected " +
                                std::to_string(tangent_dim(kind)));
  }
  std::vector<std::vector<double>> point{std::vector<double>(mean, mean + storage_dim(kind))};
  return std::make_unique<LinearPriorResidual>(std::vector<VariableKind>{kind}, std::move(point), S,
                                               Eigen::VectorXd::Zero(S.rows()));
}

}  // namespace slamlens::cost
