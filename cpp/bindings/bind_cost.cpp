// slamlens._core.cost: the running cost (Problem), residuals by name (residual_registry.hpp), linear priors.
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/map.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <optional>
#include <stdexcept>
#include <string>

#include "bindings.hpp"
#include "residual_registry.hpp"
#include "slamlens/cost/linear_prior.hpp"
#include "slamlens/cost/numerical_jacobian.hpp"
#include "slamlens/cost/problem.hpp"
#include "slamlens/cost/split_nav_state_residual.hpp"
#include "slamlens/cost/variable_chart.hpp"
#include "slamlens/models/planar/point_observation.hpp"
#include "slamlens/models/planar/unicycle.hpp"
#include "slamlens/models/relative_position.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace slamlens::bindings {

namespace {

using cost::Problem;
using cost::VariableId;
using cost::VariableKind;

void check_size(const Eigen::VectorXd& v, int n, const std::string& what) {
  if (v.size() != n) {
    throw std::invalid_argument(what + " has " + std::to_string(v.size()) + " numbers, expected " + std::to_string(n));
  }
}

Eigen::VectorXd storage_of(const Problem& p, VariableId id) {
  const cost::Variable& v = p.variable(id);
  return Eigen::Map<const Eigen::VectorXd>(v.value.data(), v.storage());
}

std::vector<VariableKind> kinds_of(const Problem& p, const std::vector<VariableId>& ids) {
  std::vector<VariableKind> kinds;
  for (VariableId id : ids) kinds.push_back(p.variable(id).kind);
  return kinds;
}

// Values and charts of a residual's variables, for the Jacobian checkers.
struct BlockPoint {
  std::vector<const double*> values;
  std::vector<manifold::ChartKind> charts;
  BlockPoint(const Problem& p, const cost::Residual& r) {
    for (VariableId id : r.variables) {
      values.push_back(p.variable(id).value.data());
      charts.push_back(p.variable(id).chart);
    }
  }
};

void register_builtin_residuals() {
  register_residual(
      "prior",
      [](const ResidualParams& p, const std::vector<VariableKind>& kinds) -> std::unique_ptr<cost::ResidualBlock> {
        if (kinds.size() != 1) throw std::invalid_argument("residual 'prior' takes exactly one variable");
        const Eigen::VectorXd mean = vector_param("prior", p, "mean", cost::storage_dim(kinds[0]));
        return cost::make_prior(kinds[0], mean.data(),
                                matrix_param("prior", p, "sqrt_information", -1, cost::tangent_dim(kinds[0])));
      },
      "S (x [-] mean) on one variable of any kind; params mean (storage), sqrt_information (m x tangent)");
  register_residual(
      "planar_unicycle",
      [](const ResidualParams& p, const std::vector<VariableKind>&) -> std::unique_ptr<cost::ResidualBlock> {
        const char* n = "planar_unicycle";
        return std::make_unique<models::planar::UnicycleResidual>(
            scalar_param(n, p, "v"), scalar_param(n, p, "omega"), scalar_param(n, p, "dt"),
            matrix_param(n, p, "sqrt_information", 3, 3));
      },
      "P1 App. C2 unicycle between Pose2 x_t, x_t+1: S (x_t+1 [-] g(x_t)); params v, omega, dt, "
      "sqrt_information (3x3)");
  for (const auto& [name, frame] : {std::make_pair(std::string("planar_point_body"), models::planar::ObservationFrame::Body),
                                    std::make_pair(std::string("planar_point_world"), models::planar::ObservationFrame::World)}) {
    const std::string residual = name;
    const models::planar::ObservationFrame f = frame;
    register_residual(
        name,
        [residual, f](const ResidualParams& p, const std::vector<VariableKind>&) -> std::unique_ptr<cost::ResidualBlock> {
          return std::make_unique<models::planar::PointObservationResidual>(
              vector_param(residual, p, "z", 2), matrix_param(residual, p, "sqrt_information", 2, 2), f);
        },
        f == models::planar::ObservationFrame::Body
            ? "Pose2 x, Point2 f: S (R(theta)^T (f - p) - z); params z (2), sqrt_information (2x2)"
            : "Pose2 x, Point2 f: S ((f - p) - z) (P1 App. C2 exactly); params z (2), sqrt_information (2x2)");
  }
  register_residual(
      "relative_position",
      [](const ResidualParams& p, const std::vector<VariableKind>&) -> std::unique_ptr<cost::ResidualBlock> {
        return std::make_unique<models::RelativePositionResidual>(
            vector_param("relative_position", p, "z", 3), matrix_param("relative_position", p, "sqrt_information", 3, 3));
      },
      "Pose T_WB, Point3 f_W: S (R^T (f - p) - z); params z (3), sqrt_information (3x3)");
}

cost::LossFunction loss_of(const std::string& name, double scale) { return cost::make_loss(name, scale); }

}  // namespace

void bind_cost(nb::module_& m) {
  register_builtin_residuals();

  m.def("registered_residuals", &registered_residuals, "name -> description of every residual add_residual knows");
  m.def(
      "storage_plus",
      [](const std::string& kind, const Eigen::VectorXd& x, const Eigen::VectorXd& delta, const std::string& chart) {
        const VariableKind k = cost::parse_variable_kind(kind);
        check_size(x, cost::storage_dim(k), "x");
        check_size(delta, cost::tangent_dim(k), "delta");
        Eigen::VectorXd out(cost::storage_dim(k));
        cost::storage_plus(k, manifold::parse_chart_kind(chart), x.data(), delta.data(), out.data());
        return out;
      },
      "kind"_a, "x"_a, "delta"_a, "chart"_a = "traditional_global", "x [+] delta on raw storage");
  m.def(
      "storage_minus",
      [](const std::string& kind, const Eigen::VectorXd& a, const Eigen::VectorXd& b, const std::string& chart) {
        const VariableKind k = cost::parse_variable_kind(kind);
        check_size(a, cost::storage_dim(k), "a");
        check_size(b, cost::storage_dim(k), "b");
        Eigen::VectorXd out(cost::tangent_dim(k));
        cost::storage_minus(k, manifold::parse_chart_kind(chart), a.data(), b.data(), out.data());
        return out;
      },
      "kind"_a, "a"_a, "b"_a, "chart"_a = "traditional_global", "a [-] b on raw storage");

  nb::class_<Problem>(m, "Problem", "The running cost c(x) = sum rho(||r_i(x)||^2) (P1 eq. 4)")
      .def(nb::init<>())
      .def(
          "add_variable",
          [](Problem& p, VariableId id, const std::string& kind, const Eigen::VectorXd& value, const std::string& chart,
             bool fixed) {
            const VariableKind k = cost::parse_variable_kind(kind);
            check_size(value, cost::storage_dim(k), "value of variable " + std::to_string(id));
            p.add_variable(id, k, manifold::parse_chart_kind(chart), value.data(), fixed);
          },
          "id"_a, "kind"_a, "value"_a, "chart"_a = "traditional_global", "fixed"_a = false,
          "kind: nav_state, bias, pose, point3, inverse_depth, pose2, point2, velocity; value: raw storage "
          "(R column-major first for nav_state/pose)")
      .def("remove_variable", &Problem::remove_variable, "id"_a)
      .def("has_variable", &Problem::has_variable, "id"_a)
      .def("variable_ids",
           [](const Problem& p) {
             std::vector<VariableId> ids;
             for (const auto& [id, v] : p.variables()) ids.push_back(id);
             return ids;
           })
      .def("kind", [](const Problem& p, VariableId id) { return std::string(cost::to_string(p.variable(id).kind)); })
      .def("chart",
           [](const Problem& p, VariableId id) { return std::string(manifold::to_string(p.variable(id).chart)); })
      .def("value", &storage_of, "id"_a)
      .def(
          "set_value",
          [](Problem& p, VariableId id, const Eigen::VectorXd& value) {
            check_size(value, p.variable(id).storage(), "value of variable " + std::to_string(id));
            p.set_value(id, value.data());
          },
          "id"_a, "value"_a)
      .def("is_fixed", [](const Problem& p, VariableId id) { return p.variable(id).fixed; })
      .def("set_fixed", &Problem::set_fixed, "id"_a, "fixed"_a = true)
      .def(
          "set_first_estimate",
          [](Problem& p, VariableId id, std::optional<Eigen::VectorXd> value) {
            const cost::Variable& v = p.variable(id);
            if (!value) {
              p.set_first_estimate(id, v.value.data());
              return;
            }
            check_size(*value, v.storage(), "first estimate of variable " + std::to_string(id));
            p.set_first_estimate(id, value->data());
          },
          "id"_a, "value"_a = nb::none(), "Jacobians w.r.t. this variable are evaluated here from now on (FEJ); "
                                          "default: its current value")
      .def("clear_first_estimate", &Problem::clear_first_estimate, "id"_a)
      .def("first_estimate",
           [](const Problem& p, VariableId id) -> std::optional<Eigen::VectorXd> {
             const cost::Variable& v = p.variable(id);
             if (!v.has_first_estimate) return std::nullopt;
             return Eigen::Map<const Eigen::VectorXd>(v.first_estimate.data(), v.storage());
           })
      .def(
          "add_residual",
          [](Problem& p, const std::string& name, const std::vector<VariableId>& ids, const ResidualParams& params,
             const std::string& loss, double loss_scale) {
            return p.add_residual(make_residual(name, params, kinds_of(p, ids)), ids, loss_of(loss, loss_scale));
          },
          "name"_a, "ids"_a, "params"_a, "loss"_a = "none", "loss_scale"_a = 1.0,
          "Add a registered residual (see registered_residuals()) on the variables `ids`")
      .def(
          "add_prior",
          [](Problem& p, VariableId id, const Eigen::VectorXd& mean, const Eigen::MatrixXd& sqrt_information,
             const std::string& loss, double loss_scale) {
            const cost::Variable& v = p.variable(id);
            check_size(mean, v.storage(), "prior mean of variable " + std::to_string(id));
            return p.add_residual(cost::make_prior(v.kind, mean.data(), sqrt_information), {id},
                                  loss_of(loss, loss_scale));
          },
          "id"_a, "mean"_a, "sqrt_information"_a, "loss"_a = "none", "loss_scale"_a = 1.0,
          "Nonlinear prior S (x [-] mean)")
      .def(
          "add_linear_prior",
          [](Problem& p, const std::vector<VariableId>& ids, const Eigen::MatrixXd& R, const Eigen::VectorXd& r0,
             const std::vector<Eigen::VectorXd>& x_star) {
            std::vector<std::vector<double>> point;
            for (const auto& x : x_star) point.emplace_back(x.data(), x.data() + x.size());
            return p.add_residual(std::make_unique<cost::LinearPriorResidual>(kinds_of(p, ids), std::move(point), R, r0),
                                  ids);
          },
          "ids"_a, "R"_a, "r0"_a, "x_star"_a, "r = R (x [-] x*) + r0 over the variables `ids` (stacked tangents)")
      .def("split_nav_state", &cost::split_nav_state, "nav"_a, "pose"_a, "velocity"_a,
           "Replace NavState `nav` by Pose `pose` and Velocity `velocity`, re-expressing every residual on it "
           "(traditional charts only); returns the new residual ids")
      .def("remove_residual", &Problem::remove_residual, "id"_a)
      .def("has_residual", &Problem::has_residual, "id"_a)
      .def("residual_ids",
           [](const Problem& p) {
             std::vector<cost::ResidualId> ids;
             for (const auto& [id, r] : p.residuals()) ids.push_back(id);
             return ids;
           })
      .def("residual_variables", [](const Problem& p, cost::ResidualId id) { return p.residual(id).variables; })
      .def("residuals_touching", &Problem::residuals_touching, "ids"_a)
      .def(
          "linear_prior",
          [](const Problem& p, cost::ResidualId id) {
            const auto* prior = dynamic_cast<const cost::LinearPriorResidual*>(p.residual(id).block.get());
            if (!prior) throw std::invalid_argument("residual " + std::to_string(id) + " is not a linear prior");
            std::vector<Eigen::VectorXd> x_star;
            for (const auto& x : prior->linearization_point()) {
              x_star.push_back(Eigen::Map<const Eigen::VectorXd>(x.data(), static_cast<Eigen::Index>(x.size())));
            }
            nb::dict d;
            d["deferred"] = !prior->has_square_root();  // read before R below computes it
            d["ids"] = p.residual(id).variables;
            d["R"] = prior->sqrt_information();
            d["r0"] = prior->r0();
            d["x_star"] = x_star;
            return d;
          },
          "id"_a, "{deferred, ids, R, r0, x_star} of a linear prior (or prior) residual; R and r0 of a deferred prior "
          "are computed here")
      .def(
          "evaluate",
          [](const Problem& p, cost::ResidualId id) {
            const cost::Residual& r = p.residual(id);
            BlockPoint at(p, r);
            const std::vector<Eigen::MatrixXd> J = cost::analytic_jacobians(*r.block, at.values.data(), at.charts.data());
            Eigen::VectorXd res(r.block->residual_dim());
            r.block->evaluate(at.values.data(), at.charts.data(), res.data(), nullptr);
            return nb::make_tuple(res, J);
          },
          "id"_a, "(whitened residual, [Jacobian per variable]) at the current values, without loss or FEJ")
      .def(
          "numerical_jacobians",
          [](const Problem& p, cost::ResidualId id, double eps) {
            const cost::Residual& r = p.residual(id);
            BlockPoint at(p, r);
            return cost::numerical_jacobians(*r.block, at.values.data(), at.charts.data(), eps);
          },
          "id"_a, "eps"_a = 1e-6, "central-difference Jacobians of a residual at the current values")
      .def("cost", nb::overload_cast<>(&Problem::cost, nb::const_))
      .def("residual_cost", nb::overload_cast<const std::vector<cost::ResidualId>&>(&Problem::cost, nb::const_),
           "ids"_a)
      .def_prop_ro("num_variables", &Problem::num_variables)
      .def_prop_ro("num_residuals", &Problem::num_residuals);
}

}  // namespace slamlens::bindings
