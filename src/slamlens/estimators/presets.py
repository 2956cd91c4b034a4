"""The named estimators of P1 Table I and P2 as settings of one engine (DESIGN.md Sec. 1).

A preset is nothing but a configuration: which states are kept, when Gauss-Newton steps are taken, what is
marginalized and which chart each navigation state uses. ``slamlens presets`` prints this table and
``--set key=value`` overrides any entry.
"""

from slamlens import _core
from slamlens.estimator_names import PEERS

# The engine's settings type: one attribute per setting of the C++ schema (cpp/slamlens/estimators/
# settings_schema.cpp: name, type, range or choices, default, where it applies, doc), checked on assignment.
Settings = _core.estimators.EngineSettings


def schema():
    """The settings, one dict each: name, type, default, choices or range, expected, applies_to, doc."""
    return _core.estimators.settings_schema()


# "Converged" for the smoothers (fls, ri-fls, okvis): a step lowers the cost by at most 1e-4 of it, or the linear
# model predicted the step's decrease to within 1e-3 of the cost (the next linearization would gain about that
# mismatch). With hundreds of rows both are below one chi-square unit, far below the cost's own spread, so more
# iterations would not move the estimate beyond its uncertainty (measurements: docs/settings.md).
SMOOTHER_CONVERGENCE = {"cost_tolerance": 1e-4, "model_tolerance": 1e-3}

# P2's fixed-lag smoothers: a 1 s horizon as GTSAM's lag (update, then marginalize what is older than the lag, so
# each update holds the peer's 12 states); landmarks anchored in a camera (P2 eq. 42: world points gain spurious
# yaw information) and re-anchored past their anchor; priors as P2 eq. 18's linear factors (prior_jacobian=fixed,
# GTSAM's LinearContainerFactor), which keep the right-invariant chart's constant nullspace unobservable.
# Why each of these, measured: docs/settings.md.
FIXED_LAG = dict(horizon_s=1.0, horizon_after_update=True, window=0, landmarks="state", marginalize="oldest",
                 landmark_model="inverse_depth", reanchor=True, gauss_newton="converged", solver="lm",
                 prior_jacobian="fixed", **SMOOTHER_CONVERGENCE)  # fmt: skip

# Each preset: the settings that differ from the schema's defaults (``slamlens presets``).
PRESETS = {
    "ekf": dict(window=1, landmarks="state", gauss_newton="one"),
    "iekf": dict(window=1, landmarks="state", gauss_newton="converged"),
    "msckf": dict(window=5, landmarks="msckf", marginalize="msckf_third", clones="pose", gauss_newton="one"),
    "imsckf": dict(window=5, landmarks="msckf", marginalize="msckf_third", clones="pose", gauss_newton="converged"),
    # OpenVINS's MSCKF (Geneva et al. 2020) as settings: 11 clones sliding one per frame (a track is used when it
    # is lost or reaches the oldest clone), first-estimate Jacobians with Forster's body-frame IMU error (FEJ
    # evaluates the IMU residual away from zero; the world-frame error then gains yaw information), and the
    # triangulation gate of long tracks at 5 px (3 px rejects about a quarter of the tracks seen by 12 stereo
    # clones at 1 px noise: the largest of 24 pixel errors). A track's residuals are linearized at the predicted
    # clones, so their spread is the innovation's, wider than the pixel noise: the Huber corner at 5 (not 3)
    # whitened px and the chi-square gate at 5 x the 95 % quantile (OpenVINS's chi2_multipler) do not
    # down-weight or drop good views, and they bound or drop gross outliers. The parallax gate at 1.5 deg and the
    # depths 0.25-40 m are OpenVINS's triangulation checks (depth at most 40 baselines: 1.4 deg). One departure
    # from OpenVINS's state (one IMU state and pose clones): every clone keeps its velocity and bias, tied by the
    # IMU residuals (clones=full), which is 2-3 % more accurate on every copy of its stream at 1.5x the CPU.
    # Measured on OpenVINS's seed-5 stream and perturbed copies of it: docs/msckf.md.
    "fej-msckf": dict(window=11, landmarks="msckf", marginalize="msckf_sliding", clones="full", gauss_newton="one",
                      fej=True, imu_error="body", max_triangulation_px=5.0, robust_scale=5.0, gating_chi2=29.96,
                      min_parallax_deg=1.5, min_depth=0.25, max_depth=40.0),  # fmt: skip
    "swf": dict(window=10, landmarks="state", marginalize="oldest", gauss_newton="one"),
    "okvis": dict(window=3, keyframes=5, landmarks="state", marginalize="okvis", gauss_newton="converged",
                  **SMOOTHER_CONVERGENCE),  # fmt: skip
    "fls": FIXED_LAG,
    "ri-fls": dict(FIXED_LAG, chart="right_invariant", imu_jacobians="identity"),
    # The classic cure of the traditional chart's spurious yaw information, beside P2's right-invariant one:
    # first-estimate Jacobians, with Forster's body-frame IMU error (the world-frame one is only equivariant, and
    # FEJ evaluates it where it is not zero).
    "fej-fls": dict(FIXED_LAG, imu_error="body", fej=True),
    # One GN step per frame keeps the linearization point current; the run ends with GN until converged. The
    # per-frame step is incremental (iSAM2's ideas: relinearization at iSAM2's threshold, the factor recomputed
    # from the first column a frame changes; docs/batch.md): relinearize_threshold=0 for the full step. The final
    # solve stops when a step gains less than 1e-6 of the cost (1e-12: 9 steps instead of 3 on a 120 s torus,
    # for 2e-5 m of ATE).
    "batch": dict(landmarks="state", marginalize="none", gauss_newton="one", batch=True, relinearize_threshold=0.1,
                  cost_tolerance=1e-6),
}

DESCRIPTIONS = {
    "ekf": "EKF: window of 1 state, landmarks in the state, one GN step per update (P1 Sec. VI)",
    "iekf": "iterated EKF: the EKF with GN until convergence",
    "msckf": "MSCKF: IMU state + pose-only clones; landmarks triangulated, used, then marginalized (P1 Alg. 2/9)",
    "imsckf": "iterated MSCKF: the MSCKF with GN until convergence",
    "fej-msckf": "OpenVINS-class MSCKF: 11 clones (pose, velocity, bias) sliding one per frame, tracks used when "
                 "lost or at the oldest clone, first-estimate Jacobians (not in P1's tables)",
    "swf": "sliding-window filter: n states with their landmarks; the oldest state is marginalized",
    "okvis": "OKVIS: IMU window n + keyframe window k; non-keyframes' visual terms dropped (Leutenegger 2015)",
    "fls": "fixed-lag smoother: 1 s horizon, LM until converged, traditional chart, anchored landmarks",
    "ri-fls": "right-invariant FLS (P2): right-invariant chart, identity-approximated IMU Jacobians (eq. 25), "
              "anchored landmarks (eq. 42); --set landmarks=smart for P2's RI-FLS smart",
    "fej-fls": "FLS with first-estimate Jacobians: traditional chart, Forster's body-frame IMU error, FEJ on the "
               "variables of marginalization priors (not in P1/P2's tables)",
    "batch": "batch: nothing marginalized; one GN step per frame, then GN until converged on the whole run",
}


def preset_settings(name):
    """The settings of preset ``name``: the schema's defaults with the preset's values (each checked)."""
    if name not in PRESETS:
        raise ValueError(f"unknown estimator preset '{name}': expected one of {', '.join(PRESETS)} (or a GTSAM "
                         f"peer: {', '.join(PEERS)})")
    settings = Settings()
    for key, value in PRESETS[name].items():
        settings.set(key, value)
    return settings


def resolve(preset, overrides=()):
    """Settings of a preset with ``key=value`` overrides applied: parsed, range-checked, applicable to the
    resulting policy and a valid combination, or a ValueError naming the item and what is valid (all in C++)."""
    return _core.estimators.apply_overrides(preset_settings(preset), list(overrides))


def caveats(settings):
    """Known-inconsistent combinations a run may still want (to compare them), as sentences to print."""
    return list(settings.notes())
