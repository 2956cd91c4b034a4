// The running cost's variables, its propagation and its report (running_cost.hpp).
#include "slamlens/estimators/running_cost.hpp"

#include <algorithm>
#include <memory>

#include "slamlens/cost/linear_prior.hpp"
#include "slamlens/cost/storage.hpp"
#include "slamlens/models/imu_residual.hpp"

namespace slamlens::estimators {

namespace {

models::ImuErrorConvention convention_of(const EngineSettings& settings) {
  if (settings.imu_error == ImuError::Body) return models::ImuErrorConvention::Body;
  return settings.chart == manifold::ChartKind::RightInvariant ? models::ImuErrorConvention::RightInvariant
                                                               : models::ImuErrorConvention::Traditional;
}

}  // namespace

RunningCost::RunningCost(const EngineSettings& settings)
    : settings_(settings),
      loss_(settings_.loss()),
      triangulation_{settings_.min_parallax_deg, settings_.min_depth, settings_.max_depth,
                     settings_.max_triangulation_px} {}

manifold::NavState RunningCost::nav_value(std::int64_t frame) const {
  return cost::load_nav_state(problem_.variable(nav_id(frame)).value.data());
}

Vec6 RunningCost::bias_value(std::int64_t frame) const {
  return Eigen::Map<const Vec6>(problem_.variable(bias_id(frame)).value.data());
}

bool RunningCost::in_window(std::int64_t frame) const {
  return problem_.has_variable(nav_id(frame)) || problem_.has_variable(pose_id(frame));
}

bool RunningCost::uses_any_camera(const FrameObservation& o) const {
  for (int c = 0; c < models::kMaxCameras; ++c) {
    if (o.seen[c] && uses_camera(c)) return true;
  }
  return false;
}

std::vector<StateEstimate> RunningCost::window_states() const {
  std::vector<StateEstimate> out;
  for (const WindowState& w : window_) {
    if (problem_.has_variable(nav_id(w.frame))) {
      out.push_back({w.frame, w.t, nav_value(w.frame), bias_value(w.frame)});
    } else {
      const manifold::Pose T = body_pose(w.frame);
      out.push_back({w.frame, w.t, {T.R, Vec3::Zero(), T.p}, Vec6::Zero(), true});
    }
  }
  return out;
}

void RunningCost::start(double t, const manifold::NavState& x0, const Vec6& bias0, const Mat15& P0,
                        const std::vector<TimedImuSample>& imu) {
  frame_ = 0;
  t_ = t;
  double storage[15];
  cost::store_nav_state(x0, storage);
  problem_.add_variable(nav_id(0), cost::VariableKind::NavState, settings_.chart, storage);
  problem_.add_variable(bias_id(0), cost::VariableKind::Bias, manifold::ChartKind::TraditionalGlobal, bias0.data());
  // P1 Alg. 2 line 1: the running cost starts as ||x_0 [-] mu_0||^2_{Sigma_0^{-1}}; S = L^{-1} for P0 = L L^T.
  const Eigen::LLT<Mat15> llt(P0);
  if (llt.info() != Eigen::Success) throw std::invalid_argument("initial covariance is not positive definite");
  const Eigen::MatrixXd S = llt.matrixL().solve(Mat15::Identity());
  std::vector<std::vector<double>> x_star{std::vector<double>(storage, storage + 15),
                                          std::vector<double>(bias0.data(), bias0.data() + 6)};
  auto prior = std::make_unique<cost::LinearPriorResidual>(
      std::vector<cost::VariableKind>{cost::VariableKind::NavState, cost::VariableKind::Bias}, x_star, S,
      Eigen::VectorXd::Zero(15));
  prior->set_fixed_jacobian((settings_.prior_jacobian == PriorJacobian::Fixed));
  problem_.add_residual(std::move(prior), {nav_id(0), bias_id(0)});
  window_.push_back({0, t, true});
  if (!imu.empty()) {
    last_imu_ = imu.back();
    have_imu_ = true;
  }
}

double RunningCost::propagate(double t, const std::vector<TimedImuSample>& imu) {
  if (!(t > t_)) throw EstimatorFailure(frame_ + 1, t, "frame time does not increase");
  if (!have_imu_ && imu.empty()) throw EstimatorFailure(frame_ + 1, t, "no IMU samples between frames");
  const std::int64_t prev = frame_;
  const manifold::NavState x_prev = nav_value(prev);
  const Vec6 b_prev = bias_value(prev);
  models::ImuPreintegration pim(settings_.imu_noise, b_prev.head<3>(), b_prev.tail<3>(), settings_.gravity,
                                imu.size() + 2, settings_.imu_integration);
  const double gap = integrate_interval(pim, have_imu_ ? last_imu_ : imu.front(), imu, t_, t);
  if (!imu.empty()) {
    last_imu_ = imu.back();
    have_imu_ = true;
  }
  ++frame_;
  t_previous_ = t_;
  t_ = t;
  double storage[15];
  cost::store_nav_state(pim.predict(x_prev, b_prev.head<3>(), b_prev.tail<3>()), storage);
  problem_.add_variable(nav_id(frame_), cost::VariableKind::NavState, settings_.chart, storage);
  problem_.add_variable(bias_id(frame_), cost::VariableKind::Bias, manifold::ChartKind::TraditionalGlobal,
                        b_prev.data());
  imu_residuals_[frame_] =
      problem_.add_residual(std::make_unique<models::ImuResidual>(pim, convention_of(settings_),
                                                                  settings_.imu_jacobians, x_prev),
                            {nav_id(prev), bias_id(prev), nav_id(frame_), bias_id(frame_)});
  window_.push_back({frame_, t, false});
  return gap;
}

void RunningCost::record_observations(const std::vector<FrameObservation>& observations) {
  tracks_in_frame_ = 0;
  for (const FrameObservation& o : observations) {
    if (!uses_any_camera(o)) continue;
    ++tracks_in_frame_;
    Track& track = tracks_[o.landmark];
    track.observations.push_back({frame_, o, -1});
    track.last_seen = frame_;
  }
}

int RunningCost::finalize() {
  solve::ConvergenceCriteria criteria;
  criteria.max_iterations = std::max(settings_.max_iterations, 20);
  criteria.relative_cost_tolerance = settings_.cost_tolerance;
  criteria.model_tolerance = settings_.model_tolerance;
  criteria.levenberg_marquardt = settings_.levenberg_marquardt();
  try {
    // Moved biases re-preintegrate their intervals; a few rounds until none moves far any more.
    int iterations = solver_.solve(problem_, criteria).iterations;
    for (int round = 0; round < 3 && reintegrate_moved_intervals() > 0; ++round) {
      iterations += solver_.solve(problem_, criteria).iterations;
    }
    return iterations;
  } catch (const std::exception& e) {
    throw EstimatorFailure(frame_, t_, std::string("final solve failed: ") + e.what());
  }
}

FrameResult RunningCost::finish(FrameResult result, std::chrono::steady_clock::time_point start) {
  result.state = {frame_, t_, nav_value(frame_), bias_value(frame_)};
  const manifold::NavState& x = result.state.x;
  if (!x.R.allFinite() || !x.v.allFinite() || !x.p.allFinite() || !result.state.bias.allFinite()) {
    throw EstimatorFailure(frame_, t_, "divergence: the estimate is not finite");
  }
  if (x.v.norm() > settings_.divergence_speed) {
    throw EstimatorFailure(frame_, t_, "divergence: speed " + std::to_string(x.v.norm()) + " m/s");
  }
  // Lost: frames in a row from which the images gave nothing. A hover or a stand-still far from the walls --
  // most of the frame's tracks there and short of parallax only -- does not count: its IMU-only stretch is judged
  // by its covariance (slamlens.estimators.health), not ended. A few low-parallax tracks among views the estimate
  // no longer explains (a diverged state) do not make a hover. Nor does a frame whose new tracks the poses
  // contradict -- refused by the triangulation at least kRefusedPerUsed times as often as a landmark is used: a
  // diverged estimate keeps a landmark or two that fit it and refuses every other track.
  constexpr int kRefusedPerUsed = 9;
  const bool hovering = result.tracks_low_parallax > 0 && 2 * result.tracks_low_parallax >= tracks_in_frame_;
  const bool contradicted = result.tracks_refused >= kRefusedPerUsed * result.landmarks_used;
  const bool images_told_something = (result.landmarks_used > 0 && !contradicted) || hovering;
  frames_without_landmarks_ = images_told_something || frame_ == 0 ? 0 : frames_without_landmarks_ + 1;
  tracks_refused_while_lost_ = frames_without_landmarks_ == 0 ? 0 : tracks_refused_while_lost_ + result.tracks_refused;
  if (frames_without_landmarks_ > settings_.max_frames_without_landmarks) {
    const std::string refused =
        tracks_refused_while_lost_ == 0
            ? ""
            : " (" + std::to_string(tracks_refused_while_lost_) +
                  " new tracks refused meanwhile: their views disagree with the estimated poses)";
    throw EstimatorFailure(frame_, t_, "no usable landmarks for " + std::to_string(frames_without_landmarks_) +
                                           " frames" + refused);
  }
  try {
    // From the last GN step's factorization when the problem has not changed since (the EKF convention:
    // the covariance at that step's linearization point); otherwise the solver refactorizes. A landmark the
    // factorization finds undetermined (its views gated away after the step) is dropped, as in update().
    for (;;) {
      try {
        // The incremental step's system is the one at its linearization points (iSAM2's marginal).
        result.covariance = settings_.incremental_batch() && incremental_.factor_current(problem_)
                                ? incremental_.covariance({nav_id(frame_), bias_id(frame_)})
                                : solver_.step_covariance(problem_, {nav_id(frame_), bias_id(frame_)});
        break;
      } catch (const solve::RankDeficientError& e) {
        const int dropped = drop_undetermined_landmarks(e.variables());
        if (dropped == 0) throw;
        result.landmarks_undetermined += dropped;
      }
    }
  } catch (const solve::RankDeficientError& e) {
    throw EstimatorFailure(frame_, t_, "covariance recovery failed: " + describe_rank_deficiency(e));
  } catch (const std::exception& e) {
    throw EstimatorFailure(frame_, t_, std::string("covariance recovery failed: ") + e.what());
  }
  for (const auto& [landmark, track] : tracks_) result.landmarks_in_window += track.in_problem || track.smart >= 0;
  result.landmarks_in_priors = landmarks_in_priors();
  result.states_in_window = static_cast<int>(window_.size());
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace slamlens::estimators
