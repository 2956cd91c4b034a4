"""Settings of the GTSAM peers: defaults and validation of user overrides (the peers' names: estimator_names)."""

import math
from dataclasses import asdict, dataclass, fields, replace

import numpy as np

from slamlens.estimator_names import PEERS as PEER_NAMES

RELINEARIZE_SKIP = {"gtsam-isam2": 10, "gtsam-inc-fls": 1}  # see PeerSettings.relinearize_skip
LANDMARK_MODELS = ("projection", "smart")  # Point3 variables with projection factors, or smart factors


def nonzero(value, if_zero):
    """``value``, or ``if_zero`` where it is zero (noise-free streams); works on arrays too."""
    return np.where(np.asarray(value, dtype=float) > 0, value, if_zero).astype(float)[()]


@dataclass
class PeerSettings:
    """What a peer run can be told (``run_peer(..., settings={...})`` overrides these by name)."""

    landmarks: str = "projection"  # or "smart" (gtsam-isam2, gtsam-inc-fls; see peers/smart.py)
    lag_s: float = 1.0  # fixed-lag smoothers' horizon (P2: 1 s); ignored by gtsam-isam2
    min_track_length: int = 3  # observations (frames) before a landmark enters the graph
    min_parallax_deg: float = 1.0  # largest angle between the track's rays before insertion (DESIGN.md Sec. 7)
    min_depth_m: float = 0.1  # triangulated point must be this far in front of every camera of its track
    max_depth_m: float = 200.0  # ... and no farther (a near-parallel track triangulates to infinity)
    max_reprojection_px: float = 5.0  # ... and reproject within this of every observation (5 sigma at 1 px)
    max_track_age_s: float = 3.0  # buffered observations of a not-yet-inserted landmark are kept this long
    # Stand-ins for zero noise: a noise-free stream writes zero densities / pixel sigma, which no Gaussian can
    # carry; only a zero is replaced, any positive calibration value is used as it is. Much smaller walks
    # (1e-7, 1e-6) make the bias chain so stiff next to the prior that GTSAM reports an indeterminant system at
    # frame 1 (tried); these are a few times below P2 Table 1's values.
    pixel_sigma_if_zero: float = 0.1  # px
    gyro_noise_if_zero: float = 1e-4  # rad/s/sqrt(Hz)
    accel_noise_if_zero: float = 1e-3  # m/s^2/sqrt(Hz)
    gyro_walk_if_zero: float = 1e-5  # rad/s^2/sqrt(Hz)
    accel_walk_if_zero: float = 1e-4  # m/s^3/sqrt(Hz)
    integration_sigma: float = 1e-4  # GTSAM IntegrationCovariance (position integration error)
    # GTSAM 4.2's PreintegrationCombinedParams.biasAccOmegaInit, as sigma^2 I_6: the bias uncertainty each
    # preintegration starts from (4.2's default: I_6, i.e. 1 rad/s and 1 m/s^2); None = GTSAM's own. GTSAM 4.3
    # removed it (borglab/gtsam#2199: an initial bias covariance belongs in a prior on the first bias).
    bias_init_sigma: float | None = None
    prior_sigma_if_zero: float = 1e-6  # replaces a zero sigma of initial_state.yaml
    huber_px: float = 0.0  # Huber threshold on pixel residuals in sigmas; 0 = plain Gaussian
    # iSAM2 (also inside the incremental FLS). relinearize_skip None = per peer: 10 (GTSAM's default) for
    # gtsam-isam2, 1 for gtsam-inc-fls. Measured on a 300 s torus: iSAM2 116 s with 10 vs 456 s with 1 for the same
    # final error (0.20 / 0.23 m); Inc. FLS final error 0.48 m with 10 vs 0.23 m with 1 at a small cost.
    relinearize_threshold: float = 0.1
    relinearize_skip: int | None = None
    covariance: bool = True  # per-frame 15x15 joint marginal of the newest state (costs a Bayes-tree query)
    # Query that marginal only at frames 0, k, 2k, ... and the last frame (k = covariance_every; 1 = every
    # frame). The states are estimated and written at every frame either way; NEES then uses the sampled frames
    # (slamlens.eval.monte_carlo pairs states with covariance stamps). Measured on a 300 s torus at k = 1: the
    # marginal took 10.1 of Inc. FLS' 27.8 CPU seconds, 15.2 of Batch FLS' 44.5, 4.0 of iSAM2's 126.
    covariance_every: int = 1

    @classmethod
    def from_dict(cls, overrides=None):
        """Defaults updated by ``overrides``; unknown names or bad values raise ValueError naming the setting."""
        overrides = dict(overrides or {})
        known = {f.name: f for f in fields(cls)}
        unknown = sorted(set(overrides) - set(known))
        if unknown:
            raise ValueError(f"unknown peer setting(s) {', '.join(unknown)}; known: {', '.join(known)}")
        settings = cls(**overrides)
        settings._validate()
        return settings

    def _validate(self):
        if self.landmarks not in LANDMARK_MODELS:
            raise ValueError(f"peer setting 'landmarks' must be one of {', '.join(LANDMARK_MODELS)}, "
                             f"got {self.landmarks!r}")  # fmt: skip
        for name, value in asdict(self).items():
            if name == "landmarks" or value is None and name in ("relinearize_skip", "bias_init_sigma"):
                continue
            values = value if isinstance(value, tuple) else (value,)
            for x in values:
                if isinstance(x, bool):
                    continue
                if not isinstance(x, (int, float)) or not math.isfinite(x) or x < 0:
                    raise ValueError(f"peer setting '{name}' must be a finite non-negative number, got {value!r}")
        zeros = [n for n, v in asdict(self).items() if n.endswith("_if_zero") and not v > 0]
        if zeros:
            raise ValueError(f"peer setting '{zeros[0]}' must be positive")
        if self.min_track_length < 1:
            raise ValueError("peer setting 'min_track_length' must be at least 1")
        if not isinstance(self.covariance_every, int) or isinstance(self.covariance_every, bool) \
                or self.covariance_every < 1:  # fmt: skip
            raise ValueError(f"peer setting 'covariance_every' must be an integer >= 1, got {self.covariance_every!r}")

    def for_peer(self, name):
        """These settings with the per-peer defaults filled in (what run.json records)."""
        if self.relinearize_skip is not None:
            return self
        return replace(self, relinearize_skip=RELINEARIZE_SKIP.get(name))  # None: not used (batch)

    def to_dict(self):
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}
