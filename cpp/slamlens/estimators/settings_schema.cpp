#include "slamlens/estimators/settings_schema.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace slamlens::estimators {

namespace {

constexpr double kInf = HUGE_VAL;
constexpr double kMaxStates = 10000;  // far beyond any window a dense solve can hold

template <class T>
using Field = T EngineSettings::*;

// Conditions under which a setting has an effect.
using S = const EngineSettings&;
const SettingCondition kEverywhere{"", nullptr};
const SettingCondition kSlidingWindow{"marginalize=oldest, okvis, msckf_third or msckf_sliding", [](S s) {
  return s.marginalize != Marginalize::None;
}};
const SettingCondition kOldest{"marginalize=oldest", [](S s) { return s.marginalize == Marginalize::Oldest; }};
const SettingCondition kHorizon{"marginalize=oldest with horizon_s > 0", [](S s) {
  return s.marginalize == Marginalize::Oldest && s.horizon_s > 0.0;
}};
const SettingCondition kOkvis{"marginalize=okvis", [](S s) { return s.marginalize == Marginalize::Okvis; }};
const SettingCondition kNoMarginalization{"marginalize=none", [](S s) {
  return s.marginalize == Marginalize::None;
}};
const SettingCondition kLandmarkVariables{"landmarks=state or msckf", [](S s) {
  return s.landmarks != Landmarks::Smart;
}};
const SettingCondition kStateLandmarks{"landmarks=state", [](S s) { return s.landmarks == Landmarks::State; }};
const SettingCondition kMsckf{"landmarks=msckf", [](S s) { return s.landmarks == Landmarks::Msckf; }};
const SettingCondition kInverseDepth{"landmarks=state with landmark_model=inverse_depth", [](S s) {
  return s.landmarks == Landmarks::State && s.landmark_model == LandmarkModel::InverseDepth;
}};
const SettingCondition kReanchor{"landmarks=state with landmark_model=inverse_depth and reanchor=true",
                                 [](S s) { return s.reanchors_landmarks(); }};
const SettingCondition kKeptPoses{
    "landmarks=state with landmark_model=inverse_depth, reanchor=true, marginalize=oldest and horizon_s > 0",
    [](S s) { return s.reanchors_landmarks() && s.marginalize == Marginalize::Oldest && s.horizon_s > 0.0; }};
const SettingCondition kConverged{"gauss_newton=converged", [](S s) { return s.until_converged(); }};
const SettingCondition kConvergedOrBatch{"gauss_newton=converged or batch=true", [](S s) {
  return s.until_converged() || (s.batch && s.marginalize == Marginalize::None);
}};
const SettingCondition kBatch{"batch=true with marginalize=none", [](S s) {
  return s.batch && s.marginalize == Marginalize::None;
}};
const SettingCondition kRobust{"robust_loss=huber or cauchy", [](S s) {
  return s.robust_loss != cost::LossFunction::Kind::Trivial;
}};

SettingSpec boolean(const char* name, Field<bool> f, SettingCondition applies, const char* doc) {
  SettingSpec spec{name, SettingType::Boolean, {}, {}, std::move(applies), doc, nullptr, nullptr};
  spec.get = [f](S s) { return SettingValue(s.*f); };
  spec.put = [f](EngineSettings& s, const SettingValue& v) { s.*f = std::get<bool>(v); };
  return spec;
}

SettingSpec integer(const char* name, Field<int> f, SettingRange range, SettingCondition applies, const char* doc) {
  SettingSpec spec{name, SettingType::Integer, {}, range, std::move(applies), doc, nullptr, nullptr};
  spec.get = [f](S s) { return SettingValue(static_cast<long long>(s.*f)); };
  spec.put = [f](EngineSettings& s, const SettingValue& v) { s.*f = static_cast<int>(std::get<long long>(v)); };
  return spec;
}

SettingSpec number(const char* name, Field<double> f, SettingRange range, SettingCondition applies, const char* doc) {
  SettingSpec spec{name, SettingType::Number, {}, range, std::move(applies), doc, nullptr, nullptr};
  spec.get = [f](S s) { return SettingValue(s.*f); };
  spec.put = [f](EngineSettings& s, const SettingValue& v) { s.*f = std::get<double>(v); };
  return spec;
}

// `names` in the order of E's values.
template <class E>
SettingSpec choice(const char* name, Field<E> f, std::vector<std::string> names, SettingCondition applies,
                   const char* doc) {
  SettingSpec spec{name, SettingType::Choice, names, {}, std::move(applies), doc, nullptr, nullptr};
  spec.get = [f, names](S s) { return SettingValue(names.at(static_cast<std::size_t>(s.*f))); };
  spec.put = [f, names](EngineSettings& s, const SettingValue& v) {
    const auto it = std::find(names.begin(), names.end(), std::get<std::string>(v));
    s.*f = static_cast<E>(it - names.begin());
  };
  return spec;
}

SettingRange closed(double lo, double hi) { return {lo, hi, false, false}; }
SettingRange positive(double hi) { return {0.0, hi, true, false}; }

std::vector<SettingSpec> make_schema() {
  using E = EngineSettings;
  return {
      integer("window", &E::window, closed(0, kMaxStates), kSlidingWindow,
              "navigation states kept (EKF = SWF with n = 1, P1 Sec. VI); okvis: the IMU window; msckf_third: the "
              "clones N_max, a third of which is dropped when reached (P1 Alg. 2); msckf_sliding: the clones kept, "
              "the oldest leaving one per frame beyond them (OpenVINS); 0 with horizon_s > 0"),
      number("horizon_s", &E::horizon_s, closed(0, 1e6), kOldest,
             "fixed-lag horizon in seconds (FLS); 0 = use window"),
      boolean("horizon_after_update", &E::horizon_after_update, kHorizon,
              "GTSAM's (and P2's) lag: a state leaving the horizon takes part in one more update before it is "
              "marginalized (at 10 Hz and 1 s each update holds 12 states, not 11)"),
      integer("keyframes", &E::keyframes, closed(0, kMaxStates), kOkvis,
              "OKVIS keyframe window k (Leutenegger et al. 2015)"),
      choice("landmarks", &E::landmarks, {"state", "msckf", "smart"}, kEverywhere,
             "landmarks kept as variables, used then marginalized (MSCKF), or smart residuals re-triangulated and "
             "eliminated at every linearization (Forster et al. 2017)"),
      choice("landmark_model", &E::landmark_model, {"world_point", "inverse_depth"}, kLandmarkVariables,
             "a landmark variable: a world point, or inverse depth anchored in a camera (P2 eq. 42)"),
      choice("marginalize", &E::marginalize, {"oldest", "msckf_third", "msckf_sliding", "okvis", "none"}, kEverywhere,
             "which states leave: beyond window or horizon_s; every third MSCKF clone; the oldest MSCKF clone "
             "beyond window, one per frame; OKVIS' IMU + keyframe windows; none (batch)"),
      choice("clones", &E::clones, {"full", "pose"}, kMsckf,
             "MSCKF clones: full (NavState + Bias, tied by the IMU residuals) or pose (P1 Alg. 2: velocity and "
             "bias marginalized; with chart=right_invariant SE(3) poses with a right-invariant error)"),
      choice("gauss_newton", &E::gauss_newton, {"one", "converged"}, kEverywhere,
             "one step per update (the filters), or steps until converged"),
      integer("max_iterations", &E::max_iterations, closed(1, 1000), kConvergedOrBatch,
              "cap on the steps of an update that runs until converged (batch's final solve: at least 20)"),
      number("cost_tolerance", &E::cost_tolerance, {0.0, 1.0, false, true}, kConvergedOrBatch,
             "converged when a step lowers the cost by at most this fraction of it (batch: of its final solve)"),
      number("model_tolerance", &E::model_tolerance, {0.0, 1.0, false, true}, kConvergedOrBatch,
             "or when the linear model predicted the step's decrease to this fraction of the cost; 0 = off"),
      choice("solver", &E::solver, {"gn", "lm"}, kEverywhere, "Gauss-Newton or Levenberg-Marquardt steps"),
      choice("chart", &E::chart, {"traditional_global", "traditional_local", "right_invariant"}, kEverywhere,
             "the navigation states' chart (P2 Sec. III)"),
      choice("imu_jacobians", &E::imu_jacobians, {"exact", "identity"}, kEverywhere,
             "the IMU residual's Jacobians: exact, or identity-approximated (P2 eq. 25, RI-FLS)"),
      choice("imu_error", &E::imu_error, {"world", "body"}, kEverywhere,
             "the IMU error: the chart family's world-frame error (P2 eqs. 35/50), or Forster's body-frame error "
             "(J N = 0 at any point, what fej needs)"),
      choice("imu_integration", &E::imu_integration, {"euler", "midpoint"}, kEverywhere,
             "each IMU step applies the specific force at its start attitude (Forster, GTSAM) or mid-step"),
      boolean("fej", &E::fej, kLandmarkVariables,
              "first-estimate Jacobians for the variables of marginalization priors"),
      choice("prior_jacobian", &E::prior_jacobian, {"exact", "fixed"}, kEverywhere,
             "a prior's Jacobian: exact R D(x), or fixed R (P2 eq. 18, GTSAM's LinearContainerFactor)"),
      boolean("reanchor", &E::reanchor, kInverseDepth,
              "a landmark still observed when its anchor state leaves is re-anchored in the oldest staying state "
              "that observes it, not marginalized with the anchor"),
      boolean("reanchor_in_prior", &E::reanchor_in_prior, kReanchor,
              "also re-anchor landmarks already in a marginalization prior, transforming the prior's columns"),
      integer("max_reanchored", &E::max_reanchored, closed(0, 1e9), kReanchor,
              "at most this many re-anchored landmarks join the leaving state's prior per marginalization, those "
              "seen by the most staying states first (each adds 3 unknowns to the dense reduced system for a "
              "frame, unless delayed_marginalization keeps them out of dense priors); the others lose the leaving "
              "state's views instead; 0 = no limit"),
      boolean("delayed_marginalization", &E::delayed_marginalization, kReanchor,
              "a leaving state whose prior would hold landmarks that stay (3 dense unknowns each) stays one more "
              "frame as a variable of its residuals frozen at their linearization, then leaves with them: the same "
              "estimate, the landmarks eliminated as 3x3 blocks; false: marginalized at once"),
      number("kept_poses_s", &E::kept_poses_s, closed(0, 1e6), kKeptPoses,
             "a state leaving the horizon that sees a landmark a staying state also sees stays, up to this many "
             "seconds longer, as its pose alone (velocity and biases marginalized: 6 unknowns) with its views, so "
             "the landmark stays a 3x3 block instead of entering a dense prior; 0 = off"),
      boolean("drop_shared_observations", &E::drop_shared_observations, kStateLandmarks,
              "approximation: a marginalized state's views of landmarks a staying state still sees are dropped, "
              "so priors never hold landmarks (VINS-Mono style; changes the estimator)"),
      boolean("stereo", &E::stereo, kEverywhere, "use the cameras beyond the first (the right one, ...) when the stream has them"),
      choice("robust_loss", &E::robust_loss, {"none", "huber", "cauchy"}, kEverywhere,
             "robust loss on reprojection residuals"),
      number("robust_scale", &E::robust_scale, positive(1e6), kRobust,
             "where the robust loss stops being quadratic, in whitened pixels"),
      number("gating_chi2", &E::gating_chi2, positive(1e12), kEverywhere,
             "chi-square gate per 2-dof observation (95 %: 5.991); one seen by n cameras uses the 2n-dof quantile"),
      number("reintegrate_gyro", &E::reintegrate_gyro, closed(0, 1e3), kEverywhere,
             "re-preintegrate an IMU interval when its first state's gyro bias moved more than this [rad/s]; "
             "0 = never"),
      number("reintegrate_accel", &E::reintegrate_accel, closed(0, 1e3), kEverywhere,
             "... or its accelerometer bias more than this [m/s^2]; 0 = never"),
      boolean("batch", &E::batch, kNoMarginalization,
              "full smoothing: after the last frame, Gauss-Newton until converged on the whole run, whose "
              "smoothed states are the trajectory"),
      number("relinearize_threshold", &E::relinearize_threshold, closed(0, 1e6), kBatch,
             "batch's per-frame step is incremental (iSAM2's ideas, docs/batch.md): a variable is relinearized "
             "when its offset from its linearization point exceeds this (max abs of its tangent components, "
             "iSAM2's relinearizeThreshold), and only the factor's columns the frame changed are recomputed; "
             "0 = every residual relinearized and the whole system refactorized at every frame"),
      boolean("defer_estimates", &E::defer_estimates, kBatch,
              "batch's incremental step: the step before the chi-square gate writes only the estimates of what "
              "it changed (the gate reads the newest views), the others once the frame's steps are done, from "
              "the same solution; false: every step writes every estimate (the same values to round-off)"),
      number("pixel_sigma", &E::pixel_sigma, closed(0, 1e6), kEverywhere,
             "measurement sigma [px]; 0 = the stream's (1 px if the stream is noise-free)"),
      integer("min_landmark_frames", &E::min_landmark_frames, closed(1, kMaxStates), kStateLandmarks,
              "window frames whose views a track needs before it becomes a landmark variable (1: a single stereo "
              "match, which one wrong match fakes, is enough)"),
      number("min_parallax_deg", &E::min_parallax_deg, {0.0, 180.0, false, true}, kEverywhere,
             "triangulation gate: smallest largest angle between a new landmark's rays [deg]"),
      number("max_triangulation_px", &E::max_triangulation_px, positive(1e6), kEverywhere,
             "triangulation gate: largest reprojection error of a new landmark's views [px]"),
      number("min_depth", &E::min_depth, positive(1e9), kEverywhere,
             "triangulation gate: nearest depth of a new landmark in each of its cameras [m]"),
      number("max_depth", &E::max_depth, positive(1e9), kEverywhere,
             "triangulation gate: farthest depth of a new landmark in each of its cameras [m]"),
      integer("max_frames_without_landmarks", &E::max_frames_without_landmarks, closed(1, 1e9), kEverywhere,
              "frames in a row without a usable landmark (a frame refusing 9 new tracks per landmark it uses "
              "counts as one; a hover, where most tracks are short of parallax only, does not) before the run is "
              "reported as failed"),
      number("divergence_speed", &E::divergence_speed, positive(1e9), kEverywhere,
             "an estimated speed above this [m/s] is reported as divergence"),
  };
}

std::string number_text(double x) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.10g", x);
  return buffer;
}

std::string lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(), [](unsigned char c) { return std::tolower(c); });
  return text;
}

[[noreturn]] void refuse(const SettingSpec& spec, const std::string& text, const std::string& why = "") {
  throw std::invalid_argument(spec.name + "=" + text + ": expected " + spec.expected() + why);
}

}  // namespace

const char* to_string(SettingType type) {
  switch (type) {
    case SettingType::Boolean: return "bool";
    case SettingType::Integer: return "int";
    case SettingType::Number: return "float";
    case SettingType::Choice: return "choice";
  }
  return "?";
}

bool SettingRange::contains(double x) const {
  return std::isfinite(x) && (lo_open ? x > lo : x >= lo) && (hi_open ? x < hi : x <= hi);
}

std::string SettingRange::text() const {
  return std::string(lo_open ? "(" : "[") + number_text(lo) + ", " + number_text(hi) + (hi_open ? ")" : "]");
}

std::string SettingSpec::expected() const {
  const bool bounded = std::isfinite(range.lo) || std::isfinite(range.hi);
  switch (type) {
    case SettingType::Boolean: return "true or false";
    case SettingType::Integer: return "an integer" + (bounded ? " in " + range.text() : std::string());
    case SettingType::Number: return (bounded ? "a number in " + range.text() : std::string("a finite number"));
    case SettingType::Choice: {
      std::string out = "one of ";
      for (std::size_t i = 0; i < choices.size(); ++i) out += (i ? ", " : "") + choices[i];
      return out;
    }
  }
  return "?";
}

const std::vector<SettingSpec>& settings_schema() {
  static const std::vector<SettingSpec> schema = make_schema();
  return schema;
}

const SettingSpec& setting_spec(const std::string& name) {
  for (const SettingSpec& spec : settings_schema()) {
    if (spec.name == name) return spec;
  }
  std::string known;
  for (const SettingSpec& spec : settings_schema()) known += (known.empty() ? "" : ", ") + spec.name;
  throw std::invalid_argument("unknown setting '" + name + "' (known: " + known + ")");
}

std::string setting_text(const SettingValue& value) {
  if (const bool* b = std::get_if<bool>(&value)) return *b ? "true" : "false";
  if (const long long* i = std::get_if<long long>(&value)) return std::to_string(*i);
  if (const double* x = std::get_if<double>(&value)) return number_text(*x);
  return std::get<std::string>(value);
}

SettingValue check_setting(const SettingSpec& spec, const SettingValue& value) {
  const std::string text = setting_text(value);
  switch (spec.type) {
    case SettingType::Boolean:
      if (!std::holds_alternative<bool>(value)) refuse(spec, text);
      return value;
    case SettingType::Integer: {
      const long long* i = std::get_if<long long>(&value);
      if (i == nullptr || !spec.range.contains(static_cast<double>(*i))) refuse(spec, text);
      return value;
    }
    case SettingType::Number: {
      double x = 0.0;
      if (const long long* i = std::get_if<long long>(&value)) {
        x = static_cast<double>(*i);
      } else if (const double* d = std::get_if<double>(&value)) {
        x = *d;
      } else {
        refuse(spec, text);
      }
      if (!spec.range.contains(x)) refuse(spec, text);
      return x;
    }
    case SettingType::Choice: {
      const std::string* s = std::get_if<std::string>(&value);
      if (s == nullptr || std::find(spec.choices.begin(), spec.choices.end(), *s) == spec.choices.end()) {
        refuse(spec, text);
      }
      return value;
    }
  }
  return value;
}

SettingValue parse_setting(const SettingSpec& spec, const std::string& text) {
  switch (spec.type) {
    case SettingType::Boolean: {
      const std::string t = lower(text);
      if (t == "true" || t == "yes" || t == "on" || t == "1") return true;
      if (t == "false" || t == "no" || t == "off" || t == "0") return false;
      refuse(spec, text);
    }
    case SettingType::Integer: {
      // Whole digits only (a sign allowed): "5", "-3"; not "5.0", "1e3" or " 5".
      const std::size_t start = !text.empty() && (text[0] == '-' || text[0] == '+') ? 1 : 0;
      if (text.size() == start || text.size() > 18 + start ||
          !std::all_of(text.begin() + start, text.end(), [](unsigned char c) { return std::isdigit(c); })) {
        refuse(spec, text);
      }
      try {
        return check_setting(spec, std::stoll(text));
      } catch (const std::invalid_argument&) {
        refuse(spec, text);  // out of range: named as the user wrote it
      }
    }
    case SettingType::Number: {
      char* end = nullptr;
      const double x = text.empty() ? 0.0 : std::strtod(text.c_str(), &end);
      if (text.empty() || end != text.c_str() + text.size() || std::isspace(static_cast<unsigned char>(text[0]))) {
        refuse(spec, text);
      }
      try {
        return check_setting(spec, x);
      } catch (const std::invalid_argument&) {
        refuse(spec, text);
      }
    }
    case SettingType::Choice:
      return check_setting(spec, text);
  }
  return text;
}

EngineSettings apply_overrides(EngineSettings settings, const std::vector<std::string>& items) {
  std::vector<std::pair<const SettingSpec*, std::string>> applied;
  for (const std::string& item : items) {
    const std::size_t eq = item.find('=');
    try {
      if (eq == std::string::npos) throw std::invalid_argument("expected key=value");
      const SettingSpec& spec = setting_spec(item.substr(0, eq));
      spec.put(settings, parse_setting(spec, item.substr(eq + 1)));
      applied.emplace_back(&spec, item);
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      // "NAME=TEXT: expected ..." already names the item.
      throw std::invalid_argument("--set " + (what.rfind(item + ": ", 0) == 0 ? what : item + ": " + what));
    }
  }
  for (const auto& [spec, item] : applied) {
    if (!spec->applies_to(settings)) {
      throw std::invalid_argument("--set " + item + ": " + spec->name + " applies only with " + spec->applies.text +
                                  ", which these settings do not have; the engine would ignore it");
    }
  }
  try {
    validate_policy(settings);
  } catch (const std::invalid_argument& e) {
    std::string list;
    for (const std::string& item : items) list += (list.empty() ? "" : " ") + item;
    throw std::invalid_argument(std::string(e.what()) + (items.empty() ? "" : " (with --set " + list + ")"));
  }
  return settings;
}

void validate_policy(const EngineSettings& s) {
  for (const SettingSpec& spec : settings_schema()) check_setting(spec, spec.get(s));
  auto fail = [](const std::string& what) { throw std::invalid_argument(what); };
  const auto window = std::to_string(s.window);
  if (s.marginalize == Marginalize::Oldest && s.window < 1 && !(s.horizon_s > 0.0)) {
    fail("window=" + window + ": marginalize=oldest needs window in [1, 10000] or horizon_s > 0");
  }
  if (s.marginalize == Marginalize::MsckfThird && s.window < 3) {
    fail("window=" + window + ": marginalize=msckf_third needs window in [3, 10000] (the clones kept)");
  }
  if (s.marginalize == Marginalize::Okvis && (s.window < 1 || s.keyframes < 1)) {
    fail("marginalize=okvis needs window (the IMU window) and keyframes in [1, 10000]; got window=" + window +
         ", keyframes=" + std::to_string(s.keyframes));
  }
  if (s.marginalize == Marginalize::MsckfSliding && s.window < 2) {
    fail("window=" + window + ": marginalize=msckf_sliding needs window in [2, 10000] (the clones kept)");
  }
  const bool msckf_marginalization =
      s.marginalize == Marginalize::MsckfThird || s.marginalize == Marginalize::MsckfSliding;
  if (s.landmarks == Landmarks::Msckf && !msckf_marginalization) {
    fail("landmarks=msckf goes with marginalize=msckf_third or msckf_sliding");
  }
  if (msckf_marginalization && s.landmarks != Landmarks::Msckf) {
    fail("marginalize=" + std::string(s.marginalize == Marginalize::MsckfThird ? "msckf_third" : "msckf_sliding") +
         " goes with landmarks=msckf");
  }
  if (s.landmarks == Landmarks::Smart && s.marginalize != Marginalize::Oldest &&
      s.marginalize != Marginalize::None) {
    fail("landmarks=smart goes with marginalize=oldest or none");
  }
  if (!(s.min_depth < s.max_depth)) {
    fail("min_depth=" + setting_text(s.min_depth) + ", max_depth=" + setting_text(s.max_depth) +
         ": expected min_depth < max_depth");
  }
  if (s.landmarks == Landmarks::Smart && s.fej) {
    // A smart residual's null-space basis N moves with the linearization point: r at x and J at the first
    // estimate would be projected on different bases (kLandmarkVariables keeps fej from applying to smart).
    fail("fej=true does not apply to landmarks=smart");
  }
}

void EngineSettings::validate() const {
  validate_policy(*this);
  if (cameras.empty() || cameras.size() > static_cast<std::size_t>(models::kMaxCameras)) {
    throw std::invalid_argument("cameras: expected 1 (mono) to " + std::to_string(models::kMaxCameras) +
                                " cameras, got " + std::to_string(cameras.size()));
  }
  const EngineSettings used = as_used();
  const bool mono = !used.stereo;
  const bool window_of_one = marginalize == Marginalize::Oldest && window == 1 && !(horizon_s > 0.0);
  if (mono && window_of_one && landmarks == Landmarks::State) {
    // With one state a mono landmark rests on two consecutive views, and the older one is marginalized into the
    // prior before the update. When the update gates out the newer view (or it becomes unusable), the single
    // view left cannot fix the depth: the landmark's block is singular and cannot even be marginalized.
    throw std::invalid_argument(
        "a window of one state (ekf, iekf) with a monocular camera is not supported: a new landmark's depth "
        "rests on two consecutive views, the older of which is marginalized before the update, so rejecting the "
        "newer one leaves the landmark undetermined (singular). Mono needs a window of >= 2 states (e.g. swf "
        "with window=2) or landmarks=msckf; ekf/iekf need stereo");
  }
  if (!(stream_pixel_sigma >= 0.0) || !std::isfinite(stream_pixel_sigma)) {
    throw std::invalid_argument("the stream's pixel sigma must be finite and >= 0");
  }
  imu_noise.validate();
}

EngineSettings EngineSettings::as_used() const {
  EngineSettings used = *this;
  used.stereo = stereo && cameras.size() >= 2;
  if (!(pixel_sigma > 0.0)) used.pixel_sigma = stream_pixel_sigma > 0.0 ? stream_pixel_sigma : 1.0;
  return used;
}

std::vector<std::string> settings_notes(const EngineSettings& s) {
  std::vector<std::string> notes;
  const bool invariant_imu = s.imu_error == ImuError::Body ||
                             (s.chart == manifold::ChartKind::RightInvariant &&
                              s.imu_jacobians == models::ImuJacobianMode::IdentityApproximation);
  if (s.fej && !invariant_imu) {
    notes.push_back(
        "fej=true with a world-frame IMU error whose J N is not zero away from zero residual: FEJ evaluates it "
        "there and gains yaw information (fls fej=true: orientation NEES 71 on P2's torus); use imu_error=body "
        "(the fej-fls preset) or the right-invariant chart with imu_jacobians=identity (docs/consistency.md)");
  }
  return notes;
}

}  // namespace slamlens::estimators
