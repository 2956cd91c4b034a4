#include "residual_registry.hpp"

#include <stdexcept>

namespace slamlens::bindings {

namespace {

struct Entry {
  ResidualFactory factory;
  std::string doc;
};

std::map<std::string, Entry>& registry() {
  static std::map<std::string, Entry> r;
  return r;
}

const Eigen::MatrixXd& get(const std::string& residual, const ResidualParams& p, const std::string& key) {
  const auto it = p.find(key);
  if (it == p.end()) throw std::invalid_argument("residual '" + residual + "': missing parameter '" + key + "'");
  if (!it->second.allFinite()) {
    throw std::invalid_argument("residual '" + residual + "': parameter '" + key + "' is not finite");
  }
  return it->second;
}

std::string shape(const Eigen::MatrixXd& m) { return std::to_string(m.rows()) + "x" + std::to_string(m.cols()); }

}  // namespace

void register_residual(const std::string& name, ResidualFactory factory, const std::string& doc) {
  registry()[name] = {std::move(factory), doc};
}

std::unique_ptr<cost::ResidualBlock> make_residual(const std::string& name, const ResidualParams& params,
                                                   const std::vector<cost::VariableKind>& kinds) {
  const auto it = registry().find(name);
  if (it == registry().end()) {
    std::string known;
    for (const auto& [n, e] : registry()) known += (known.empty() ? "" : ", ") + n;
    throw std::invalid_argument("unknown residual '" + name + "': registered are " + known);
  }
  return it->second.factory(params, kinds);
}

std::map<std::string, std::string> registered_residuals() {
  std::map<std::string, std::string> out;
  for (const auto& [n, e] : registry()) out[n] = e.doc;
  return out;
}

double scalar_param(const std::string& residual, const ResidualParams& p, const std::string& key) {
  const Eigen::MatrixXd& m = get(residual, p, key);
  if (m.size() != 1) {
    throw std::invalid_argument("residual '" + residual + "': parameter '" + key + "' must be a scalar, got " +
                                shape(m));
  }
  return m(0, 0);
}

Eigen::VectorXd vector_param(const std::string& residual, const ResidualParams& p, const std::string& key, int n) {
  const Eigen::MatrixXd& m = get(residual, p, key);
  if (m.size() != n || (m.cols() != 1 && m.rows() != 1)) {
    throw std::invalid_argument("residual '" + residual + "': parameter '" + key + "' must have " +
                                std::to_string(n) + " entries, got " + shape(m));
  }
  return Eigen::Map<const Eigen::VectorXd>(m.data(), n);
}

Eigen::MatrixXd matrix_param(const std::string& residual, const ResidualParams& p, const std::string& key, int rows,
                             int cols) {
  const Eigen::MatrixXd& m = get(residual, p, key);
  if ((rows >= 0 && m.rows() != rows) || (cols >= 0 && m.cols() != cols)) {
    throw std::invalid_argument("residual '" + residual + "': parameter '" + key + "' must be " +
                                (rows >= 0 ? std::to_string(rows) : std::string("m")) + "x" +
                                (cols >= 0 ? std::to_string(cols) : std::string("n")) + ", got " + shape(m));
  }
  return m;
}

}  // namespace slamlens::bindings
