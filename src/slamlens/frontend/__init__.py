"""Stereo visual front ends on real images, writing the measurement stream (DESIGN.md Sec. 4).

- ``brisk``: P1's front end (Sec. VI-A, Appendix D2): BRISK, Hamming stereo matching with an epipolar check,
  four-way frame-to-frame check (:mod:`.brisk_tracker`);
- ``klt``: pyramidal Lucas-Kanade tracking with forward-backward and epipolar checks (:mod:`.klt_tracker`).

Both share the stereo geometry of the rig (:mod:`.stereo_geometry`), the stereo test (:mod:`.stereo_check`), the
motion check (:mod:`.motion_check`), landmark creation and bookkeeping (:mod:`.stereo_frontend`, :mod:`.landmark_map`).
:func:`run_frontend` turns a EuRoC folder into a stream; :func:`ensure_frontend_stream` caches it.
"""

from slamlens.frontend.brisk_tracker import BriskTracker
from slamlens.frontend.cache import ensure_frontend_stream
from slamlens.frontend.images import FrameSkipped
from slamlens.frontend.klt_tracker import KltTracker
from slamlens.frontend.run import FrontendRun, make_tracker, run_frontend
from slamlens.frontend.settings import TRACKERS, FrontendSettings

__all__ = ["BriskTracker", "KltTracker", "FrameSkipped", "FrontendRun", "FrontendSettings", "TRACKERS",
           "ensure_frontend_stream", "make_tracker", "run_frontend"]  # fmt: skip
