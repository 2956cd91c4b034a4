// The order of P1's moves, the same for every preset (engine.hpp); what each move does is the running cost's
// and the policies'.
#include "slamlens/estimators/engine.hpp"

namespace slamlens::estimators {

namespace {

EngineSettings validated(const EngineSettings& settings) {
  settings.validate();
  return settings.as_used();
}

}  // namespace

Engine::Engine(const EngineSettings& settings)
    : cost_(validated(settings)),
      landmarks_(make_landmark_policy(cost_.settings().landmarks)),
      marginalization_(make_marginalization_policy(cost_.settings().marginalize)) {}

FrameResult Engine::initialize(double t, const manifold::NavState& x0, const Vec6& bias0, const Mat15& P0,
                               const std::vector<TimedImuSample>& imu,
                               const std::vector<FrameObservation>& observations) {
  const auto start = std::chrono::steady_clock::now();
  if (cost_.started()) throw std::logic_error("Engine::initialize called twice");
  FrameResult result;
  cost_.start(t, x0, bias0, P0, imu);
  cost_.record_observations(observations);
  landmarks_->add_vision(cost_, observations, Departures{}, result);
  landmarks_->add_vision_after_marginalization(cost_, observations, result);
  result.iterations = cost_.update(result, *landmarks_);
  return cost_.finish(result, start);
}

FrameResult Engine::process_frame(double t, const std::vector<TimedImuSample>& imu,
                                  const std::vector<FrameObservation>& observations) {
  const auto start = std::chrono::steady_clock::now();
  if (!cost_.started()) throw std::logic_error("Engine::process_frame before initialize");
  FrameResult result;
  try {
    result.imu_gap_s = cost_.propagate(t, imu);
    cost_.record_observations(observations);
    marginalization_->observe(cost_, observations);
    const Departures leaving = marginalization_->departures(cost_);
    landmarks_->add_vision(cost_, observations, leaving, result);
    for (std::int64_t frame : leaving.drop_vision) cost_.drop_visual_residuals(frame);
    for (const std::vector<std::int64_t>& frames : leaving.before_update) landmarks_->marginalize(cost_, frames);
    landmarks_->add_vision_after_marginalization(cost_, observations, result);
    result.iterations = cost_.update(result, *landmarks_);
    landmarks_->after_update(cost_, leaving);
  } catch (const EstimatorFailure&) {
    throw;
  } catch (const solve::RankDeficientError& e) {
    throw EstimatorFailure(cost_.frame(), t, cost_.describe_rank_deficiency(e));
  } catch (const std::exception& e) {
    throw EstimatorFailure(cost_.frame(), t, e.what());
  }
  return cost_.finish(result, start);
}

}  // namespace slamlens::estimators
