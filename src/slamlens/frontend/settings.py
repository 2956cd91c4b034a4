"""Front-end settings: one dataclass for both trackers; its fields (with the tracker name) key the stream cache
(:mod:`slamlens.frontend.cache`)."""

from dataclasses import dataclass, replace

from slamlens.settings_overrides import parse_overrides

TRACKERS = ("brisk", "klt")
# How KLT evens out the two cameras' brightness before any flow: a global histogram equalization of each image,
# OpenCV's CLAHE (local, 8 x 8 tiles), or nothing.
KLT_EQUALIZATIONS = ("global", "clahe", "none")
# Bumped whenever the front end's output changes for the same settings, so old caches are not reused.
FRONTEND_VERSION = 4


@dataclass(frozen=True)
class FrontendSettings:
    # Stereo geometry, shared by both trackers (pixel-equivalent, see stereo_geometry.epipolar_error_px).
    max_epipolar_px: float = 2.0
    min_depth_m: float = 0.2  # closer than the EuRoC rig can focus / match reliably
    max_depth_m: float = 40.0  # beyond ~40 m the 11 cm baseline leaves < 1.3 px of disparity
    # Outlier rejection of frame-to-frame matches: reprojection into the predicted pose, or PnP RANSAC.
    max_reprojection_px: float = 3.0
    ransac_iterations: int = 200
    min_pnp_points: int = 8
    # A frame with fewer usable stereo features than this (and nothing tracked) is skipped as textureless.
    min_stereo_features: int = 5
    min_image_std: float = 2.0  # gray-level standard deviation below which an image is called blank
    pixel_sigma: float = 1.0  # written to the stream's calibration.yaml for the back ends
    # BRISK (P1 Appendix D2).
    brisk_threshold: int = 30  # OpenCV's default FAST/AGAST score threshold
    brisk_octaves: int = 3  # P1's (OpenCV's default); 0 detects on one scale at a third of the cost (docs/frontend.md)
    max_hamming: int = 90  # of 512 bits; mutual best matches further apart are not matches
    max_track_motion_px: float = 120.0  # frame-to-frame search radius at 20 Hz
    # KLT.
    klt_target_features: int = 300
    klt_min_distance_px: int = 15
    klt_quality: float = 0.001  # relative to the best corner; 0.01 finds only ~180 corners on V1_01
    klt_grid_columns: int = 8  # detection cells; each holds at most its share of the target
    klt_grid_rows: int = 5
    klt_retry_frames: int = 2  # a cell found short of corners is searched again after this many frames
    # Every flow starts from a prediction, so an 11 px window and 10 iterations converge; on rendered flights the
    # 11 px window tracks with less drift than 15 px (and 15 px than 31 px), see docs/frontend.md, "Speed".
    klt_window: int = 11
    klt_levels: int = 3  # pyramid levels above the image, frame to frame and for new corners left -> right
    klt_stereo_levels: int = 1  # left -> right for tracks starting at their own last disparity
    klt_back_levels: int = 0  # the forward-backward check's way back, which starts at the original pixel
    klt_equalization: str = "global"  # KLT_EQUALIZATIONS; "none" keeps 79 of ~210 stereo matches (docs/frontend.md)
    klt_iterations: int = 10  # per pyramid level
    klt_max_fb_px: float = 0.5  # forward-backward round-trip error

    def __post_init__(self):
        if self.klt_equalization not in KLT_EQUALIZATIONS:
            raise ValueError(f"klt_equalization={self.klt_equalization}: expected one of {', '.join(KLT_EQUALIZATIONS)}")

    def with_overrides(self, items):
        """A copy with ``key=value`` strings applied (``--set`` on the command line), parsed as every ``--set`` is
        (:mod:`slamlens.settings_overrides`): values take the field's type, and an unknown key or a value of the
        wrong type or an unknown choice is a clear ValueError."""
        return replace(self, **parse_overrides(type(self), items))
