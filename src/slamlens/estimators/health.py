"""An estimator's verdict on its own consistency, from what it sees without ground truth.

Per frame the engine reports (FrameResult) the whitened chi-square of the frame's visual terms after the update
and its rows, how many observations the chi-square gate rejected and how many undetermined landmarks it dropped,
the longest stretch of the frame's IMU interval without a sample, and the state's covariance. :class:`HealthMonitor`
tests them over a sliding window of frames:

- ``residuals``: the window's summed visual chi-square above the ``CHI2_CONFIDENCE`` quantile of the chi-square
  distribution with the window's rows as degrees of freedom. A consistent estimate leaves residuals no larger
  than the pixel noise (after an update they are smaller); an estimate pulled away from the images by a wrong
  IMU prediction leaves the images' residuals large, up to the gate;
- ``rejections``: more than ``MAX_REJECTION_RATE`` of the window's observations rejected by the gate (under the
  null hypothesis the 95 % gate rejects at most about 5 % over a window of the fault suite's unfaulted runs, 10 %
  outliers at most 18 %, a 0.3 m/s^2 accelerometer bias jump 20-94 %): the images disagree with the prediction,
  or the images are mostly wrong;
- ``imu gap``: an IMU interval with a stretch of more than ``MAX_IMU_GAP_S`` without a sample (integrated
  across from the last sample: the prediction over it is a guess);
- ``imu only``: a frame with no usable landmark whose position standard deviation exceeds
  ``MAX_IMU_ONLY_POSITION_SIGMA_M`` (dead reckoning has drifted too far to be trusted);
- ``imu saturated``: one axis of the gyro or accelerometer read the same nonzero value for
  ``MIN_SATURATED_SAMPLES`` consecutive samples. A noisy sensor never repeats itself that long (EuRoC's ADIS16448:
  white noise of several quantization steps per sample, so ten equal readings in a row have a probability below
  1e-9); a clipped one does, at its range limit, and the IMU prediction over the stretch is wrong by the clipped
  part. Checked only when the stream declares IMU noise (a noise-free simulation repeats itself when still).

(The position covariance of visual-inertial odometry grows with the distance flown -- position and yaw are not
observable -- so its growth alone is not a fault.)

The run's status is ``failed`` when the estimator stopped, ``degraded`` when any frame was flagged (run.json
lists the flagged stretches with their reasons), else ``ok``. The thresholds are constants of this module,
chosen on the fault suite (tests/test_faults.py, docs/reliability.md) so that unfaulted runs stay ``ok``.
"""

from collections import deque
from dataclasses import dataclass, field

import numpy as np
from scipy.stats import chi2

WINDOW_FRAMES = 20
CHI2_CONFIDENCE = 0.9999
MAX_REJECTION_RATE = 0.2
MAX_IMU_GAP_S = 0.1
MAX_IMU_ONLY_POSITION_SIGMA_M = 0.5
MIN_SATURATED_SAMPLES = 10
IMU_AXES = ("gyro x", "gyro y", "gyro z", "accel x", "accel y", "accel z")
IMU_UNITS = ("rad/s",) * 3 + ("m/s^2",) * 3
POSITION = slice(6, 9)  # rows of the position error in the 15x15 covariance (dtheta, dv, dp, db_g, db_a)


@dataclass
class FrameHealth:
    """The per-frame record (one row of health.csv): the statistics and the reasons the frame was flagged."""

    frame: int
    t: float
    chi2: float
    dof: int
    used: int
    rejected: int
    undetermined: int
    refused: int  # tracks whose views fit no point (triangulation), not a gate rejection: not in the rate
    low_parallax: int  # tracks short of parallax only (a hover, a stand-still): the images carry no translation
    imu_gap_s: float
    position_sigma_m: float
    reasons: list = field(default_factory=list)


HEALTH_COLUMNS = ("frame", "t", "chi2", "dof", "used", "rejected", "undetermined", "refused", "low_parallax",
                  "imu_gap_s", "position_sigma_m", "flags")


def health_row(h):
    """One line of health.csv."""
    flags = ";".join(r.split(":", 1)[0] for r in h.reasons)
    return (f"{h.frame},{h.t:.6f},{h.chi2:.6g},{h.dof},{h.used},{h.rejected},{h.undetermined},{h.refused},"
            f"{h.low_parallax},{h.imu_gap_s:.6f},{h.position_sigma_m:.6g},{flags}\n")


class ImuSaturation:
    """Per IMU axis, the run of consecutive equal readings, carried across frames (a clipped stretch spans many)."""

    def __init__(self):
        self.last = np.full(6, np.nan)
        self.held = np.zeros(6, dtype=int)

    def add(self, omega, accel):
        """The frame's samples ((N, 3) each); returns the axes held at one nonzero value for at least
        ``MIN_SATURATED_SAMPLES`` samples so far, as (axis, value, samples)."""
        readings = np.hstack([np.asarray(omega, dtype=float).reshape(-1, 3),
                              np.asarray(accel, dtype=float).reshape(-1, 3)])
        for row in readings:
            same = (row == self.last) & (row != 0.0)
            self.held = np.where(same, self.held + 1, 1)
            self.last = row
        return [(axis, float(self.last[axis]), int(self.held[axis])) for axis in range(6)
                if readings.size and self.held[axis] >= MIN_SATURATED_SAMPLES]


class HealthMonitor:
    """``m.add(frame, t, result, imu)`` per frame (result: the engine's FrameResult; imu: the frame's IMU samples,
    with ``omega`` and ``accel``); ``m.summary(failure)`` at the end. ``imu_noise_declared``: the stream's IMU has
    noise, so repeated readings mean saturation."""

    def __init__(self, window=WINDOW_FRAMES, imu_noise_declared=True):
        self.window = deque(maxlen=window)
        self.frames = []
        self.undetermined = 0
        self.saturation = ImuSaturation() if imu_noise_declared else None

    def add(self, frame, t, result, imu=None):
        sigma = float(np.sqrt(max(np.max(np.linalg.eigvalsh(result.covariance[POSITION, POSITION])), 0.0)))
        h = FrameHealth(frame, float(t), float(result.visual_chi2), int(result.visual_dof), int(result.landmarks_used),
                        int(result.landmarks_rejected), int(result.landmarks_undetermined), int(result.tracks_refused),
                        int(result.tracks_low_parallax), float(result.imu_gap_s), sigma)  # fmt: skip
        self.undetermined += h.undetermined
        self.window.append(h)
        h.reasons = self._reasons(h)
        if self.saturation is not None and imu is not None:
            held = self.saturation.add(imu.omega, imu.accel)
            if held:
                axes = ", ".join(f"{IMU_AXES[a]} read {v:g} {IMU_UNITS[a]} for {n} samples" for a, v, n in held)
                h.reasons.append(f"imu saturated: {axes} in a row (a clipped sensor, at its range limit)")
        self.frames.append(h)
        return h

    def _reasons(self, h):
        reasons = []
        full = len(self.window) == self.window.maxlen
        dof = sum(w.dof for w in self.window)
        total = sum(w.chi2 for w in self.window)
        if full and dof > 0 and total > chi2.ppf(CHI2_CONFIDENCE, dof):
            reasons.append(f"residuals: chi-square {total:.0f} over the last {len(self.window)} frames, above its "
                           f"{CHI2_CONFIDENCE:.2%} bound {chi2.ppf(CHI2_CONFIDENCE, dof):.0f} ({dof} dof)")
        seen = sum(w.used + w.rejected for w in self.window)
        rejected = sum(w.rejected for w in self.window)
        if full and seen > 0 and rejected > MAX_REJECTION_RATE * seen:
            reasons.append(f"rejections: {rejected} of {seen} observations rejected over the last "
                           f"{len(self.window)} frames (> {MAX_REJECTION_RATE:.0%})")
        if h.imu_gap_s > MAX_IMU_GAP_S:
            reasons.append(f"imu gap: {h.imu_gap_s:.2f} s without an IMU sample before this frame")
        if h.used == 0 and h.position_sigma_m > MAX_IMU_ONLY_POSITION_SIGMA_M:
            reasons.append(f"imu only: no usable landmark, position sigma {h.position_sigma_m:.2f} m")
        return reasons

    def status(self, failure=""):
        if failure:
            return "failed"
        return "degraded" if any(h.reasons for h in self.frames) else "ok"

    def summary(self, failure=""):
        """The ``health`` object of run.json: status, the flagged stretches (first/last frame and time, reasons),
        counts over the run."""
        stretches = []
        for h in self.frames:
            for reason in h.reasons:
                kind = reason.split(":", 1)[0]
                last = next((s for s in reversed(stretches) if s["reason"] == kind), None)
                if last is not None and last["last_frame"] >= h.frame - 1:
                    last["last_frame"], last["last_t"] = h.frame, h.t
                    last["frames"] += 1
                else:
                    stretches.append({"reason": kind, "first_frame": h.frame, "last_frame": h.frame,
                                      "first_t": h.t, "last_t": h.t, "frames": 1, "detail": reason})  # fmt: skip
        return {
            "status": self.status(failure),
            "flagged_frames": sum(bool(h.reasons) for h in self.frames),
            "stretches": stretches,
            "landmarks_rejected": sum(h.rejected for h in self.frames),
            "landmarks_undetermined_dropped": self.undetermined,
            "tracks_refused": sum(h.refused for h in self.frames),
            "max_imu_gap_s": max((h.imu_gap_s for h in self.frames), default=0.0),
            "window_frames": self.window.maxlen,
        }

    def message(self, failure=""):
        """One line for run.json's message and the console: why a run is degraded."""
        s = self.summary(failure)
        if s["status"] != "degraded":
            return ""
        parts = [f"{x['reason']} at frames {x['first_frame']}-{x['last_frame']} (t = {x['first_t']:.2f}-"
                 f"{x['last_t']:.2f} s)" for x in s["stretches"][:3]]  # fmt: skip
        more = len(s["stretches"]) - 3
        return "degraded: " + "; ".join(parts) + (f"; and {more} more" if more > 0 else "")
