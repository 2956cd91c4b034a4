// Re-anchoring an inverse-depth landmark (P2 eq. 42) before its anchor state is marginalized.
//
// An inverse-depth landmark l is defined relative to its anchor x_a, so it cannot outlive x_a. Marginalizing it
// with x_a ends the track: later views of the same point start a new landmark, and the link between the views
// before and after is lost (a fixed-lag smoother on world points, e.g. GTSAM's, keeps the point while it is
// observed). Instead, while l appears in no residual but its own reprojections -- with marginalize=oldest that
// holds the first time: x_a is the oldest state observing l, so no earlier marginalization touched it -- its
// cost is the sum of those reprojections, a function of (poses, l). The map l -> l' = inverse depth of the same
// world point in the camera of x_b is a bijection for fixed poses, so re-expressing every reprojection in l' is
// an exact change of variables of the nonlinear cost: same minimum, same Hessian after elimination. x_a is then
// marginalized with its view of l' (now an ordinary two-state reprojection) and l' stays in the window, now in
// x_a's prior. A landmark already in a prior keeps the old rule (marginalized with its anchor): moving it would
// need the prior's columns transformed by the map's Jacobian. x_b is the oldest staying state observing l (so
// l' usually goes with the next marginalization). Measured on 6 x 30 s mono torus runs (ri-fls): ATE 0.073 ->
// 0.068 m, NEES position/orientation/pose 2.51/2.34/5.36 -> 2.99/2.46/5.72, 1.5 -> 2.2 ms/frame. The newest
// observer instead (l' lives ~1 s longer, entangled with ever older linearization points of the prior) gives
// the same ATE (0.068 m) at NEES 4.37/3.27/7.31 and 7.6 ms/frame: worse on both counts.
#include "slamlens/estimators/engine.hpp"
#include "slamlens/models/landmark.hpp"

namespace slamlens::estimators {

void Engine::reanchor_landmarks(const std::set<std::int64_t>& leaving) {
  const manifold::Pose& T_BA = settings_.cameras[0].T_BC;
  for (auto& [landmark, track] : tracks_) {
    if (!track.in_problem || !leaving.count(track.anchor)) continue;
    const cost::VariableId lm = landmark_variable(landmark);
    if (!problem_.has_variable(lm)) continue;
    std::int64_t new_anchor = -1;
    std::size_t reprojections = 0;
    for (const TrackObservation& o : track.observations) {
      if (o.residual < 0) continue;
      ++reprojections;
      if (new_anchor < 0 && !leaving.count(o.frame)) new_anchor = o.frame;  // in time order: the oldest
    }
    if (new_anchor < 0 || problem_.variable(lm).residuals.size() != reprojections) continue;
    // The landmark's world point from the old anchor, and its inverse depth in the new anchor's left camera.
    const manifold::Pose xa = body_pose(track.anchor), xb = body_pose(new_anchor);
    const Vec3 l_old(problem_.variable(lm).value.data());
    const Vec3 p_W = xa.R * (T_BA.R * models::point_from_inverse_depth(l_old) + T_BA.p) + xa.p;
    const Vec3 p_B = T_BA.R.transpose() * (xb.R.transpose() * (p_W - xb.p) - T_BA.p);
    if (!(p_B.z() > 0.0)) continue;  // behind the new anchor's camera: no inverse depth; marginalize as before
    for (TrackObservation& o : track.observations) {
      if (o.residual < 0) continue;
      problem_.remove_residual(o.residual);
      o.residual = -2;  // to be re-added below
    }
    const Vec3 l_new = models::inverse_depth_from_point(p_B);
    problem_.set_value(lm, l_new.data());
    if (problem_.variable(lm).has_first_estimate) problem_.clear_first_estimate(lm);  // was in the old chart
    track.anchor = new_anchor;
    for (TrackObservation& o : track.observations) {
      if (o.residual == -2) add_reprojection(landmark, track, o);
    }
  }
}

}  // namespace slamlens::estimators
