#pragma once
// Residuals that Python can add by name: Problem.add_residual(name, ids, params). Each layer registers its
// residual blocks from its bind_<layer>() (cost: prior, planar models, relative_position; models: IMU and
// reprojection) with register_residual(name, factory, doc).
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "slamlens/cost/residual_block.hpp"

namespace slamlens::bindings {

// Parameters by name; scalars arrive as 1x1, vectors as n x 1 (src/slamlens/cost.py converts them).
using ResidualParams = std::map<std::string, Eigen::MatrixXd>;
// kinds: the kinds of the variables the residual is added on, in order.
using ResidualFactory = std::function<std::unique_ptr<cost::ResidualBlock>(
    const ResidualParams& params, const std::vector<cost::VariableKind>& kinds)>;

void register_residual(const std::string& name, ResidualFactory factory, const std::string& doc);
std::unique_ptr<cost::ResidualBlock> make_residual(const std::string& name, const ResidualParams& params,
                                                   const std::vector<cost::VariableKind>& kinds);
// name -> doc for every registered residual.
std::map<std::string, std::string> registered_residuals();

// Parameter readers that name the residual and the parameter in their errors.
double scalar_param(const std::string& residual, const ResidualParams& p, const std::string& key);
Eigen::VectorXd vector_param(const std::string& residual, const ResidualParams& p, const std::string& key, int n);
Eigen::MatrixXd matrix_param(const std::string& residual, const ResidualParams& p, const std::string& key, int rows,
                             int cols);  // cols < 0: any number of rows (rows < 0) or columns

}  // namespace slamlens::bindings
