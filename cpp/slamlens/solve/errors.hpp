#pragma once
// Raised when a linear system that must be positive definite is not: the named variables are not determined
// by the residuals touching them (rank deficiency), or round-off/robust weights made it indefinite.
#include <stdexcept>
#include <string>
#include <vector>

#include "slamlens/cost/problem.hpp"

namespace slamlens::solve {

class RankDeficientError : public std::runtime_error {
 public:
  RankDeficientError(const std::string& context, std::vector<cost::VariableId> variables)
      : std::runtime_error(message(context, variables)), context_(context), variables_(std::move(variables)) {}
  const std::vector<cost::VariableId>& variables() const { return variables_; }
  // What was being solved (e.g. "landmark elimination (Schur complement)").
  const std::string& context() const { return context_; }

 private:
  static std::string message(const std::string& context, const std::vector<cost::VariableId>& variables) {
    std::string ids;
    for (std::size_t i = 0; i < variables.size(); ++i) ids += (i ? ", " : "") + std::to_string(variables[i]);
    return context + ": not positive definite in the directions of variable(s) [" + ids +
           "]; they are not determined by their residuals (add a prior, fix them, or ask for explicit "
           "regularization)";
  }
  std::string context_;
  std::vector<cost::VariableId> variables_;
};

}  // namespace slamlens::solve
