#pragma once
// Robust losses rho(s) of the squared whitened residual norm s = ||r||^2, applied by the standard
// iteratively-reweighted least squares: the block's residual and Jacobians are scaled by sqrt(rho'(s)),
// so the normal equations see weight rho'(s) (Triggs et al., "Bundle adjustment - a modern synthesis", Sec. 3.3;
// the second-order correction term is dropped). The block's cost contribution is rho(s).
// With the running cost c = sum ||r||^2 of P1 eq. (4), the trivial loss is rho(s) = s.
#include <cmath>
#include <stdexcept>
#include <string>

namespace slamlens::cost {

struct LossFunction {
  enum class Kind { Trivial, Huber, Cauchy };
  Kind kind = Kind::Trivial;
  double scale = 1.0;  // delta: the whitened residual norm where the loss stops being quadratic

  // Huber:  rho = s for s <= delta^2, else 2 delta sqrt(s) - delta^2.
  // Cauchy: rho = delta^2 log(1 + s / delta^2).
  double rho(double s) const {
    const double d2 = scale * scale;
    switch (kind) {
      case Kind::Trivial: return s;
      case Kind::Huber: return s <= d2 ? s : 2.0 * scale * std::sqrt(s) - d2;
      case Kind::Cauchy: return d2 * std::log1p(s / d2);
    }
    return s;
  }

  // rho'(s), the IRLS weight.
  double weight(double s) const {
    const double d2 = scale * scale;
    switch (kind) {
      case Kind::Trivial: return 1.0;
      case Kind::Huber: return s <= d2 ? 1.0 : scale / std::sqrt(s);
      case Kind::Cauchy: return 1.0 / (1.0 + s / d2);
    }
    return 1.0;
  }
};

inline LossFunction make_loss(const std::string& name, double scale) {
  if (!(scale > 0.0)) throw std::invalid_argument("robust loss scale must be > 0, got " + std::to_string(scale));
  if (name == "none" || name == "trivial") return {LossFunction::Kind::Trivial, scale};
  if (name == "huber") return {LossFunction::Kind::Huber, scale};
  if (name == "cauchy") return {LossFunction::Kind::Cauchy, scale};
  throw std::invalid_argument("unknown robust loss '" + name + "': expected none, huber or cauchy");
}

inline const char* to_string(LossFunction::Kind kind) {
  switch (kind) {
    case LossFunction::Kind::Trivial: return "none";
    case LossFunction::Kind::Huber: return "huber";
    case LossFunction::Kind::Cauchy: return "cauchy";
  }
  return "?";
}

}  // namespace slamlens::cost
