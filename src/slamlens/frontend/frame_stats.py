"""Per-frame front-end statistics, the ``--stats`` table and its summary."""

import math
from dataclasses import asdict, dataclass, fields

import numpy as np


@dataclass
class FrameStats:
    frame: int = 0
    t_ns: int = 0
    keypoints_left: int = 0
    keypoints_right: int = 0
    stereo_candidates: int = 0  # left/right correspondences before the epipolar test
    epipolar_inliers: int = 0
    stereo_matches: int = 0  # accepted (epipolar and depth) stereo features
    epipolar_max_px: float = float("nan")  # largest residual among the stereo observations written
    tracked: int = 0  # landmarks carried over from the previous frame (after outlier rejection)
    rejected: int = 0  # frame-to-frame matches rejected by the motion check
    previous_landmarks: int = 0
    new_landmarks: int = 0
    observations: int = 0
    motion_check: str = ""
    ms: float = 0.0

    @property
    def epipolar_inlier_ratio(self):
        return self.epipolar_inliers / self.stereo_candidates if self.stereo_candidates else float("nan")

    @property
    def survival(self):
        """Fraction of the previous frame's landmarks still tracked in this one."""
        return self.tracked / self.previous_landmarks if self.previous_landmarks else float("nan")

    def row(self):
        d = asdict(self)
        d["epipolar_inlier_ratio"] = self.epipolar_inlier_ratio
        d["survival"] = self.survival
        return d


TABLE_COLUMNS = [("frame", "frame", "{:d}"), ("keypoints_left", "kp_L", "{:d}"), ("keypoints_right", "kp_R", "{:d}"),
                 ("stereo_matches", "stereo", "{:d}"), ("epipolar_inlier_ratio", "epi_in", "{:.2f}"),
                 ("epipolar_max_px", "epi_max", "{:.2f}"), ("tracked", "tracked", "{:d}"),
                 ("survival", "surv", "{:.2f}"), ("rejected", "rej", "{:d}"), ("new_landmarks", "new", "{:d}"),
                 ("motion_check", "check", "{}"), ("ms", "ms", "{:.1f}")]  # fmt: skip


def _cell(fmt, value):
    if isinstance(value, float) and math.isnan(value):
        return "-"
    return fmt.format(value)


def format_table(stats):
    """The per-frame table as aligned text."""
    rows = [[h for _, h, _ in TABLE_COLUMNS]]
    for s in stats:
        r = s.row()
        rows.append([_cell(fmt, r[key]) for key, _, fmt in TABLE_COLUMNS])
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    return "\n".join("  ".join(c.rjust(w) for c, w in zip(r, widths)) for r in rows)


def summarize(stats, track_lengths):
    """Summary numbers over a run: means/minima per frame and the track-length distribution."""
    if not stats:
        return {"frames": 0}
    stereo = np.array([s.stereo_matches for s in stats])
    ratio = np.array([s.epipolar_inlier_ratio for s in stats])
    survival = np.array([s.survival for s in stats[1:]]) if len(stats) > 1 else np.array([np.nan])
    tracked = np.array([s.tracked for s in stats[1:]]) if len(stats) > 1 else np.array([0])
    ms = np.array([s.ms for s in stats])
    lengths = np.asarray(track_lengths) if len(track_lengths) else np.array([0])
    return {
        "frames": len(stats),
        "stereo_matches_mean": float(stereo.mean()),
        "stereo_matches_min": int(stereo.min()),
        "epipolar_inlier_ratio_mean": float(np.nanmean(ratio)) if np.isfinite(ratio).any() else float("nan"),
        "epipolar_max_px": float(np.nanmax([s.epipolar_max_px for s in stats] + [0.0])),
        "tracked_mean": float(tracked.mean()),
        "tracked_min": int(tracked.min()),
        "survival_mean": float(np.nanmean(survival)) if np.isfinite(survival).any() else float("nan"),
        "survival_min": float(np.nanmin(survival)) if np.isfinite(survival).any() else float("nan"),
        "landmarks": int(np.asarray(track_lengths).size),
        "track_length_mean": float(lengths.mean()),
        "track_length_median": float(np.median(lengths)),
        "track_length_max": int(lengths.max()),
        "tracks_ge_10": int(np.sum(lengths >= 10)),
        "ms_per_frame": float(ms.mean()),
    }


LOW_FEATURE_COUNT = 30  # stereo features below which a frame is reported as weakly constrained


def low_feature_stretches(stats, t0_ns, threshold=LOW_FEATURE_COUNT):
    """Consecutive frames with fewer than ``threshold`` observations: ``[{start_s, end_s, frames, min_features}]``
    (seconds after ``t0_ns``), for the stream's meta and the run's run.json."""
    stretches, current = [], None
    for s in stats:
        if s.observations < threshold:
            if current is None:
                current = {"start_s": (s.t_ns - t0_ns) * 1e-9, "frames": 0, "min_features": s.observations}
            current.update(end_s=(s.t_ns - t0_ns) * 1e-9, frames=current["frames"] + 1,
                           min_features=min(current["min_features"], s.observations))  # fmt: skip
        elif current is not None:
            stretches.append(current)
            current = None
    if current is not None:
        stretches.append(current)
    return [{k: round(v, 3) if isinstance(v, float) else v for k, v in c.items()} for c in stretches]


def stream_notes(meta):
    """What a front end reported about its input (a stream's meta), for run.json: the stretches with too few
    features and the skipped frames."""
    meta = meta or {}
    return {key: meta[key] for key in ("low_feature_stretches", "skipped") if meta.get(key)}


def format_summary(summary):
    return "\n".join(f"{k:28s} {v:.3f}" if isinstance(v, float) else f"{k:28s} {v}" for k, v in summary.items())


STATS_FIELDS = [f.name for f in fields(FrameStats)]
