#include "slamlens/cost/variable_chart.hpp"

#include <cmath>

#include "slamlens/manifold/chart_jacobians.hpp"

namespace slamlens::cost {

namespace {

// Pose2's heading is kept in (-pi, pi]; its chart is additive modulo 2 pi.
double wrap_angle(double a) { return std::atan2(std::sin(a), std::cos(a)); }

}  // namespace

void storage_plus(VariableKind kind, manifold::ChartKind chart, const double* x, const double* delta, double* out) {
  switch (kind) {
    case VariableKind::NavState: {
      const manifold::NavStateChart c{chart};
      store_nav_state(c.plus(load_nav_state(x), Eigen::Map<const Vec9>(delta)), out);
      return;
    }
    case VariableKind::Pose: {
      const manifold::PoseChart c{chart};
      store_pose(c.plus(load_pose(x), Eigen::Map<const Vec6>(delta)), out);
      return;
    }
    case VariableKind::Pose2:
      out[0] = x[0] + delta[0];
      out[1] = x[1] + delta[1];
      out[2] = wrap_angle(x[2] + delta[2]);
      return;
    case VariableKind::Bias:
    case VariableKind::Point3:
    case VariableKind::InverseDepth:
    case VariableKind::Point2:
    case VariableKind::Velocity:
      for (int i = 0; i < storage_dim(kind); ++i) out[i] = x[i] + delta[i];
      return;
  }
}

void storage_minus(VariableKind kind, manifold::ChartKind chart, const double* a, const double* b, double* delta) {
  switch (kind) {
    case VariableKind::NavState: {
      const manifold::NavStateChart c{chart};
      Eigen::Map<Vec9>{delta} = c.minus(load_nav_state(a), load_nav_state(b));
      return;
    }
    case VariableKind::Pose: {
      const manifold::PoseChart c{chart};
      Eigen::Map<Vec6>{delta} = c.minus(load_pose(a), load_pose(b));
      return;
    }
    case VariableKind::Pose2:
      delta[0] = a[0] - b[0];
      delta[1] = a[1] - b[1];
      delta[2] = wrap_angle(a[2] - b[2]);
      return;
    case VariableKind::Bias:
    case VariableKind::Point3:
    case VariableKind::InverseDepth:
    case VariableKind::Point2:
    case VariableKind::Velocity:
      for (int i = 0; i < storage_dim(kind); ++i) delta[i] = a[i] - b[i];
      return;
  }
}

void storage_minus_jacobian(VariableKind kind, manifold::ChartKind chart, const double* x, const double* x0,
                            double* jacobian) {
  const int d = tangent_dim(kind);
  Eigen::Map<Eigen::MatrixXd> D(jacobian, d, d);
  D.setIdentity();
  switch (kind) {
    case VariableKind::NavState:
      D = manifold::nav_minus_jacobian(chart, load_nav_state(x), load_nav_state(x0));
      return;
    case VariableKind::Pose:
      D = manifold::pose_minus_jacobian(chart, load_pose(x), load_pose(x0));
      return;
    case VariableKind::Bias:
    case VariableKind::Point3:
    case VariableKind::InverseDepth:
    case VariableKind::Pose2:
    case VariableKind::Point2:
    case VariableKind::Velocity:
      return;
  }
}

}  // namespace slamlens::cost
