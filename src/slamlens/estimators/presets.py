"""The named estimators of P1 Table I and P2 as settings of one engine (DESIGN.md Sec. 1).

A preset is nothing but a configuration: which states are kept, when Gauss-Newton steps are taken, what is
marginalized and which chart each navigation state uses. ``slamlens presets`` prints this table and
``--set key=value`` overrides any entry.
"""

from dataclasses import asdict, dataclass, replace

from slamlens.settings_overrides import parse_overrides


@dataclass(frozen=True)
class Settings:
    """Engine settings. Every preset below fills in these fields."""

    window: int = 1  # navigation states kept (EKF = SWF with n = 1, P1 Sec. VI); clones for the MSCKF
    max_window: int = 0  # MSCKF N_max: when reached, a third of the clones is dropped (P1 Alg. 2); 0 = window
    horizon_s: float = 0.0  # fixed-lag horizon in seconds (FLS); 0 = use `window`
    # GTSAM's (and P2's) lag: a state leaving the horizon takes part in one more update before it is marginalized
    horizon_after_update: bool = False
    keyframes: int = 0  # OKVIS keyframe window k (0 = no keyframes)
    # state | msckf | smart: kept as variables, used-then-marginalized, or smart residuals (re-triangulated and
    # eliminated at every linearization, Forster et al. 2017; with marginalize=oldest or none)
    landmarks: str = "state"
    landmark_model: str = "world_point"  # world_point | inverse_depth (anchored in a camera, P2 eq. 42)
    marginalize: str = "oldest"  # oldest | msckf_third | msckf_sliding | okvis | none
    # MSCKF clones: pose (P1 Alg. 2: velocity and bias marginalized; with chart=right_invariant SE(3) poses with a
    # right-invariant error, the decoupled RI-MSCKF's clones) | full (NavState + Bias)
    clones: str = "full"
    gauss_newton: str = "one"  # one | converged
    max_iterations: int = 10  # cap for "converged"
    cost_tolerance: float = 1e-12  # "converged": stop when a step lowers the cost by at most this fraction
    model_tolerance: float = 0.0  # "converged": or when the linear model predicted the decrease to this fraction
    solver: str = "gn"  # gn | lm
    chart: str = "traditional_global"  # traditional_global | traditional_local | right_invariant
    imu_jacobians: str = "exact"  # exact | identity (P2 eq. 25, used by RI-FLS)
    # world: the IMU error of the chart's family (P2 eqs. 35/50), a world-frame error weighted at a frozen estimate,
    # so J N = O(residual); body: Forster's body-frame error (GTSAM's factor up to the frame of its v, p rows),
    # J N = 0 at any point. FEJ evaluates residuals away from zero, so only body (or ri + identity) keeps the
    # nullspace under fej=true (models/imu_residual.hpp, tests/test_vio_nullspace.py)
    imu_error: str = "world"
    # midpoint: each IMU step applies the force at its mid-step attitude; euler: at its start (Forster, GTSAM),
    # a velocity error of dt^2/2 |w x a| per step that made every preset overconfident on P2's 300 s torus
    # (fls, 5 runs: position NEES 11.9 -> 5.6, RMSE 0.88 -> 0.65 m; models/imu_preintegration.hpp)
    imu_integration: str = "midpoint"
    fej: bool = False  # first-estimate Jacobians for the variables of marginalization priors
    # exact: a prior r = R (x [-] x*) + r0 has the Jacobian R D(x), D = d(x [-] x*)/dx, the exact derivative;
    # fixed: R at any x, the linear factor of P2 eq. 18 (GTSAM's LinearContainerFactor). Only fixed keeps the
    # right-invariant chart's constant nullspace out of R (cost/linear_prior.hpp): ri-fls on table2's 10 streams,
    # NEES 3.65 / 6.12 / 9.90 -> 3.17 / 4.29 / 7.58 (inside the band), position RMSE 0.483 -> 0.451 m.
    prior_jacobian: str = "exact"
    # inverse_depth: a landmark still observed when its anchor state leaves is re-anchored in the oldest staying
    # window state observing it (an exact change of variables while it is in no prior), not marginalized with it
    reanchor: bool = False
    # with reanchor: also landmarks already in a marginalization prior, whose columns are transformed by the change
    # of variables (exact to first order at the prior's linearization point); otherwise marginalized with the anchor
    reanchor_in_prior: bool = False
    # landmarks=state, opt-in approximation: a marginalized state's views of landmarks that a staying state still
    # sees are dropped, not marginalized, so priors never hold landmarks (EngineSettings::drop_shared_observations).
    # swf on a 150-landmark MH_01 replay (100 frames): CPU 29 -> 7.8 ms per frame, but ATE 0.0037 -> 0.14 m (at
    # t0 + 60 s: 0.0044 -> 0.11 m). okvis and fls are unchanged there (no landmark reaches their priors). Off: P1's
    # exact estimators.
    drop_shared_observations: bool = False
    stereo: bool = True
    # none | huber | cauchy. Huber at 3 sigma bounds the pull of an outlier on the step before the chi-square gate
    # removes it, and leaves inliers (99 % of them below 3 sigma) their least-squares weight. Without it one
    # wrong match in fifty ended every preset but msckf on the 10 s built-in replay (60 landmarks per frame,
    # tests/test_outliers_routine.py); P1's equivalence theorems are about plain least squares: their tests
    # (tests/test_theorems_*) build their problems without a loss, and tests comparing presets with them set none.
    robust_loss: str = "huber"
    robust_scale: float = 3.0  # whitened residual norm (sigmas) where the loss turns linear
    gating_chi2: float = 5.991  # chi-square 95 % for 2 dof, per observation
    # Re-preintegrate an IMU interval when the bias estimate of its first state moved more than this from the
    # preintegration's linearization point (0 = never). The first-order bias correction neglects terms of order
    # |w| dt^3 |db_g|^2 (rotation) and |db_g| |db_a| dt^2 (velocity); measured with EuRoC's ADIS16448 noise and
    # 1 rad/s (benchmarks/bias_correction_error.py): for moves up to 0.02 rad/s and 0.1 m/s^2 they stay below
    # 1e-2 sigma of the preintegrated deltas at 10-20 Hz (rotation < 3e-4 sigma, velocity < 1e-2 sigma), while
    # 0.2 rad/s with 0.5 m/s^2 at 10 Hz gives 0.7 sigma in velocity. Only states kept past their first update
    # (windows, smoothers, full MSCKF clones) ever move; an EKF marginalizes each interval at once.
    reintegrate_gyro: float = 0.02  # rad/s
    reintegrate_accel: float = 0.1  # m/s^2
    batch: bool = False  # keep everything: full smoothing
    pixel_sigma: float = 0.0  # measurement sigma [px]; 0 = the stream's (1 px if the stream is noise-free)
    min_parallax_deg: float = 1.0  # triangulation gate for new landmarks
    max_triangulation_px: float = 3.0  # largest reprojection error of a new landmark's views


# Allowed values of the string settings.
CHOICES = {
    "landmarks": ("state", "msckf", "smart"),
    "landmark_model": ("world_point", "inverse_depth"),
    "marginalize": ("oldest", "msckf_third", "msckf_sliding", "okvis", "none"),
    "clones": ("pose", "full"),
    "gauss_newton": ("one", "converged"),
    "solver": ("gn", "lm"),
    "chart": ("traditional_global", "traditional_local", "right_invariant"),
    "imu_jacobians": ("exact", "identity"),
    "imu_error": ("world", "body"),
    "prior_jacobian": ("exact", "fixed"),
    "imu_integration": ("midpoint", "euler"),
    "robust_loss": ("none", "huber", "cauchy"),
}

# "Converged" for the smoothers (fls, ri-fls, okvis): a step lowers the cost by at most 1e-4 of it, or the linear
# model predicted the step's decrease to within 1e-3 of the cost (the next linearization would gain about that
# mismatch). With hundreds of rows both are below one chi-square unit, far below the cost's own spread. On 30 s P2
# torus runs (seeds 0, 1, 2) that cuts the LM iterations per frame (the re-solve after gating included) from 6.0
# (fls) / 11.1 (ri-fls, whose approximate IMU Jacobians never reach round-off) to about 1.2, with the ATE within
# 1e-4 m of iterating to round-off (1e-12, no model test: 0.0798 / 0.0796 m on seed 0); okvis on the stereo replay
# (100 frames, 150 landmarks per frame): 9.4 -> 2.2 GN iterations, ATE 0.0086 m either way.
SMOOTHER_CONVERGENCE = {"cost_tolerance": 1e-4, "model_tolerance": 1e-3}

PRESETS = {
    "ekf": Settings(window=1, landmarks="state", gauss_newton="one"),
    "iekf": Settings(window=1, landmarks="state", gauss_newton="converged"),
    "msckf": Settings(window=5, max_window=5, landmarks="msckf", marginalize="msckf_third", clones="pose",
                      gauss_newton="one"),  # fmt: skip
    "imsckf": Settings(window=5, max_window=5, landmarks="msckf", marginalize="msckf_third", clones="pose",
                       gauss_newton="converged"),  # fmt: skip
    # OpenVINS's MSCKF (Geneva et al. 2020) as settings: 11 clones sliding one per frame (a track is used when it
    # is lost or reaches the oldest clone), first-estimate Jacobians with Forster's body-frame IMU error (FEJ
    # evaluates the IMU residual away from zero; the world-frame error then gains yaw information), and the
    # triangulation gate of long tracks at 5 px (3 px rejects about a quarter of the tracks seen by 12 stereo
    # clones at 1 px noise: the largest of 24 pixel errors). Measured on OpenVINS's seed-5 stream: docs/msckf.md.
    "fej-msckf": Settings(window=11, max_window=11, landmarks="msckf", marginalize="msckf_sliding", clones="pose",
                          gauss_newton="one", fej=True, imu_error="body", max_triangulation_px=5.0),  # fmt: skip
    "swf": Settings(window=10, landmarks="state", marginalize="oldest", gauss_newton="one"),
    "okvis": Settings(window=3, keyframes=5, landmarks="state", marginalize="okvis", gauss_newton="converged",
                      **SMOOTHER_CONVERGENCE),  # fmt: skip
    # P2 anchors landmarks in a camera frame (eq. 42); with world points both FLS variants gain spurious yaw
    # information (orientation NEES ~12 on 6 x 30 s torus runs, 2.3 with anchored landmarks). Re-anchoring
    # (engine_reanchor.cpp) keeps a landmark past its anchor: ATE 0.073 -> 0.068 m on those runs, NEES
    # position/orientation/pose 2.51/2.34/5.36 -> 2.99/2.46/5.72 (expected 3/3/6), 1.5 -> 2.2 ms per frame.
    # The 1 s horizon is GTSAM's lag, as P2 ran it (IncrementalFixedLagSmoother: update, then marginalize what is
    # older than the lag), so each update holds the same 12 states as the peer's: ATE 0.068 -> 0.066 m (ri-fls),
    # NEES 2.95/2.62/5.61 (benchmarks/fls_accuracy.py). Re-anchoring landmarks already in a prior
    # (reanchor_in_prior) keeps them as long as GTSAM keeps its points, but measured no better (0.066 m) at NEES
    # 4.4/3.5/7.5 and 2.5x the time: off.
    # Their priors are P2 eq. 18's linear factors (prior_jacobian=fixed, as GTSAM's LinearContainerFactor): on
    # table2's 10 streams (300 s torus, NEES over the last 10 s) ri-fls 3.65 / 6.12 / 9.90 -> 3.17 / 4.29 / 7.58,
    # inside the 95 % band, position RMSE 0.483 -> 0.451 m (GTSAM Inc. FLS 3.78 / 5.19 / 8.64, 0.496 m); fls
    # 4.71 / 7.86 / 11.20 -> 4.52 / 7.23 / 10.56, 0.602 -> 0.591 m.
    "fls": Settings(horizon_s=1.0, horizon_after_update=True, window=0, landmarks="state",
                    landmark_model="inverse_depth", reanchor=True, marginalize="oldest", gauss_newton="converged",
                    solver="lm", prior_jacobian="fixed", **SMOOTHER_CONVERGENCE),  # fmt: skip
    "ri-fls": Settings(horizon_s=1.0, horizon_after_update=True, window=0, landmarks="state",
                       landmark_model="inverse_depth", reanchor=True, marginalize="oldest", gauss_newton="converged",
                       solver="lm", chart="right_invariant", imu_jacobians="identity", prior_jacobian="fixed",
                       **SMOOTHER_CONVERGENCE),  # fmt: skip
    # The classic cure of the traditional chart's spurious yaw information, beside P2's right-invariant one:
    # first-estimate Jacobians, with Forster's body-frame IMU error (the world-frame one is only equivariant, and
    # FEJ evaluates it where it is not zero: fls fej=true alone had orientation NEES 71). On table2's 10 streams
    # (300 s torus, last 10 s): NEES 3.65 / 4.51 / 7.71, inside the 95 % band, position RMSE 0.569 m, the same to
    # 4 digits with either prior_jacobian (FEJ evaluates a prior at its x*, where D = I).
    "fej-fls": Settings(horizon_s=1.0, horizon_after_update=True, window=0, landmarks="state",
                        landmark_model="inverse_depth", reanchor=True, marginalize="oldest", gauss_newton="converged",
                        solver="lm", imu_error="body", fej=True, prior_jacobian="fixed",
                        **SMOOTHER_CONVERGENCE),  # fmt: skip
    # One GN step per frame keeps the linearization point current; the run ends with GN until converged.
    "batch": Settings(window=0, landmarks="state", marginalize="none", gauss_newton="one", batch=True),
}

DESCRIPTIONS = {
    "ekf": "EKF: window of 1 state, landmarks in the state, one GN step per update (P1 Sec. VI)",
    "iekf": "iterated EKF: the EKF with GN until convergence",
    "msckf": "MSCKF: IMU state + pose-only clones; landmarks triangulated, used, then marginalized (P1 Alg. 2/9)",
    "imsckf": "iterated MSCKF: the MSCKF with GN until convergence",
    "fej-msckf": "OpenVINS-class MSCKF: 11 pose clones sliding one per frame, tracks used when lost or at the "
                 "oldest clone, first-estimate Jacobians (not in P1's tables)",
    "swf": "sliding-window filter: n states with their landmarks; the oldest state is marginalized",
    "okvis": "OKVIS: IMU window n + keyframe window k; non-keyframes' visual terms dropped (Leutenegger 2015)",
    "fls": "fixed-lag smoother: 1 s horizon, LM until converged, traditional chart, anchored landmarks",
    "ri-fls": "right-invariant FLS (P2): right-invariant chart, identity-approximated IMU Jacobians (eq. 25), "
              "anchored landmarks (eq. 42); --set landmarks=smart for P2's RI-FLS smart",
    "fej-fls": "FLS with first-estimate Jacobians: traditional chart, Forster's body-frame IMU error, FEJ on the "
               "variables of marginalization priors (not in P1/P2's tables)",
    "batch": "batch: nothing marginalized; one GN step per frame, then GN until converged on the whole run",
}


def resolve(preset, overrides=()):
    """Settings of a preset with ``key=value`` overrides applied; unknown names are clear errors."""
    if preset not in PRESETS:
        raise ValueError(f"unknown estimator preset '{preset}': expected one of {', '.join(PRESETS)}")
    return replace(PRESETS[preset], **parse_overrides(Settings, overrides, CHOICES))


def caveats(settings):
    """Known-inconsistent combinations a run may still want (to compare them), as sentences to print."""
    notes = []
    invariant_imu = settings.imu_error == "body" or (
        settings.chart == "right_invariant" and settings.imu_jacobians == "identity")
    if settings.fej and not invariant_imu:
        notes.append("fej=true with a world-frame IMU error whose J N is not zero away from zero residual: FEJ "
                     "evaluates it there and gains yaw information (fls fej=true: orientation NEES 71 on P2's torus); "
                     "use imu_error=body (the fej-fls preset) or the right-invariant chart with imu_jacobians=identity "
                     "(docs/consistency.md)")
    return notes


def as_dict(settings):
    return asdict(settings)
