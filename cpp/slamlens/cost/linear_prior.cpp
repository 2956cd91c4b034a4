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
  gradient_.noalias() = R_.transpose() * r0_;
}

std::unique_ptr<LinearPriorResidual> LinearPriorResidual::deferred(
    std::vector<VariableKind> kinds, std::vector<std::vector<double>> linearization_point,
    Eigen::MatrixXd information, Eigen::VectorXd gradient, Eigen::VectorXd shift, SquareRoot square_root) {
  const Eigen::Index n = information.rows();
  // Validated through the eager constructor with a placeholder R (no rows): kinds, points and dimensions.
  std::unique_ptr<LinearPriorResidual> prior(new LinearPriorResidual(
      std::move(kinds), std::move(linearization_point), Eigen::MatrixXd(0, n), Eigen::VectorXd(0),
      std::move(information)));
  if (gradient.size() != n || shift.size() != n || !gradient.allFinite() || !shift.allFinite() || !square_root) {
    throw std::invalid_argument("deferred linear prior: gradient and shift need " + std::to_string(n) +
                                " finite entries, and a square root function");
  }
  prior->shift_ = std::move(shift);
  // R^T r0 with r0 = r0' - R shift and R^T r0' = b: b - H shift.
  prior->gradient_ = gradient - prior->information_ * prior->shift_;
  prior->square_root_gradient_ = std::move(gradient);
  prior->square_root_ = std::move(square_root);
  return prior;
}

void LinearPriorResidual::materialize() const {
  square_root_(information_, square_root_gradient_, R_, r0_);
  if (R_.cols() != information_.cols() || r0_.size() != R_.rows() || !R_.allFinite() || !r0_.allFinite()) {
    throw std::runtime_error("deferred linear prior: the square root of its information is not a finite " +
                             std::to_string(information_.cols()) + "-column factor");
  }
  // Variable by variable, as the marginalization moves an eager prior's r0 to the first estimates.
  for (std::size_t k = 0; k < kinds_.size() && R_.rows() > 0; ++k) {
    const int d = tangent_dim(kinds_[k]);
    if (!shift_.segment(offsets_[k], d).isZero(0.0)) {
      r0_ -= R_.middleCols(offsets_[k], d) * shift_.segment(offsets_[k], d);
    }
  }
  square_root_ = nullptr;
  square_root_gradient_.resize(0);
}

void LinearPriorResidual::minus(const double* const* values, const manifold::ChartKind* charts, double* delta) const {
  for (std::size_t k = 0; k < kinds_.size(); ++k) {
    storage_minus(kinds_[k], charts[k], values[k], x_star_[k].data(), delta + offsets_[k]);
  }
}

bool LinearPriorResidual::chart_jacobian(int k, const double* value, manifold::ChartKind chart, double* D) const {
  const VariableKind kind = kinds_[k];
  const bool vector_kind = kind != VariableKind::NavState && kind != VariableKind::Pose;
  if (fixed_jacobian_ || vector_kind || std::equal(value, value + storage_dim(kind), x_star_[k].data())) return false;
  storage_minus_jacobian(kind, chart, value, x_star_[k].data(), D);
  return true;
}

bool LinearPriorResidual::evaluate(const double* const* values, const manifold::ChartKind* charts, double* residual,
                                   double* const* jacobians) const {
  if (square_root_) materialize();
  minus(values, charts, delta_.data());
  Eigen::Map<Eigen::VectorXd> r(residual, R_.rows());
  r.noalias() = R_ * delta_;
  r += r0_;
  if (jacobians == nullptr) return true;
  for (std::size_t k = 0; k < kinds_.size(); ++k) {
    if (jacobians[k] == nullptr) continue;
    const int d = tangent_dim(kinds_[k]);
    Eigen::Map<Eigen::MatrixXd> J(jacobians[k], R_.rows(), d);
    if (chart_jacobian(static_cast<int>(k), values[k], charts[k], D_)) {
      J.noalias() = R_.middleCols(offsets_[k], d) * Eigen::Map<const Eigen::MatrixXd>(D_, d, d);
    } else {
      J = R_.middleCols(offsets_[k], d);
    }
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
