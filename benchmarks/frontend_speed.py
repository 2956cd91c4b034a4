"""CPU time per stereo frame of the two front ends on one core, with OpenCV's own calls timed alone as the floor.

Runs ``brisk`` and ``klt`` over the first ``--frames`` stereo pairs (default: all 95) of a EuRoC folder (default:
the shared real V1_01_easy_head), with OpenCV and numpy's BLAS on one thread. Every OpenCV call the trackers make
(BRISK detect+describe, CLAHE, pyramidal LK, Shi-Tomasi, BFMatcher, PnP RANSAC and refinement) is wrapped and its
CPU time (``time.process_time``) summed: that is the floor no Python glue can go under. BRISK's sparse stereo
matching (numpy) is timed too and shown as part of the glue. Prints per tracker the CPU ms per frame, the OpenCV
floor, the ratio, the split per call, and the target of issue 22 (KLT <= 8 ms, BRISK <= 25 ms). Image decoding
(PNG) is outside the timed part, as it is outside a tracker. ``--set key=value`` changes a front-end setting.

Run: ``.venv/bin/python benchmarks/frontend_speed.py [--euroc DIR] [--frames 95] [--trackers klt brisk]
[--set brisk_octaves=0]``"""

import bench_common  # noqa: F401  (pins BLAS to one thread first)

import argparse  # noqa: E402
import time  # noqa: E402
from collections import defaultdict  # noqa: E402

import cv2  # noqa: E402

cv2.setNumThreads(1)  # one core: OpenCV's own worker threads would add CPU time on the other core

from slamlens.datasets.euroc import read_euroc  # noqa: E402
from slamlens.datasets.paths import shared_data_dir  # noqa: E402
from slamlens.frontend import FrontendSettings, descriptor_matching, make_tracker  # noqa: E402
from slamlens.frontend.images import load_stereo_pair  # noqa: E402
from slamlens.io.calibration import stereo_rig  # noqa: E402

TARGET_MS = {"klt": 8.0, "brisk": 25.0}
MODULE_CALLS = ("calcOpticalFlowPyrLK", "goodFeaturesToTrack", "solvePnPRansac", "solvePnPRefineLM", "batchDistance",
                "buildOpticalFlowPyramid", "Rodrigues")  # fmt: skip


class Clock:
    """CPU seconds spent inside wrapped OpenCV calls, per call name."""

    def __init__(self):
        self.seconds = defaultdict(float)

    def wrap(self, name, fn):
        def timed(*args, **kwargs):
            t0 = time.process_time()
            try:
                return fn(*args, **kwargs)
            finally:
                self.seconds[name] += time.process_time() - t0

        return timed


class TimedObject:
    """An OpenCV algorithm object (BRISK, CLAHE) whose methods are timed."""

    def __init__(self, obj, clock, prefix):
        self._obj, self._clock, self._prefix = obj, clock, prefix

    def __getattr__(self, name):
        return self._clock.wrap(f"{self._prefix}.{name}", getattr(self._obj, name))


def measure(euroc, tracker_name, frames, overrides=()):
    sequence = read_euroc(euroc)
    rig = stereo_rig(*sequence.cameras)
    settings = FrontendSettings().with_overrides(overrides)
    pairs = [load_stereo_pair(sequence.images.left[k], sequence.images.right[k], rig, settings.min_image_std)
             for k in range(min(frames, len(sequence.images)))]  # fmt: skip
    clock, numpy_clock = Clock(), Clock()
    matcher = descriptor_matching._MATCHER
    sparse = {name: getattr(descriptor_matching, name) for name in ("hamming", "_sparse_nearest")}
    originals = {name: getattr(cv2, name) for name in MODULE_CALLS if hasattr(cv2, name)}
    try:
        for name, fn in originals.items():
            setattr(cv2, name, clock.wrap(name, fn))
        tracker = make_tracker(tracker_name, rig, settings)
        descriptor_matching._MATCHER = TimedObject(matcher, clock, "BFMatcher")
        for name, fn in sparse.items():
            setattr(descriptor_matching, name, numpy_clock.wrap("sparse Hamming matching (numpy)", fn))
        for attr, label in (("detector", tracker_name.upper()), ("_clahe", "CLAHE")):
            if hasattr(tracker, attr):
                setattr(tracker, attr, TimedObject(getattr(tracker, attr), clock, label))
        t0 = time.process_time()
        for k, (left, right) in enumerate(pairs):
            tracker.process(int(sequence.images.t_ns[k]), left, right)
        total = time.process_time() - t0
    finally:
        for name, fn in originals.items():
            setattr(cv2, name, fn)
        descriptor_matching._MATCHER = matcher
        for name, fn in sparse.items():
            setattr(descriptor_matching, name, fn)
    n = len(pairs)
    floor = sum(clock.seconds.values())
    print(f"{tracker_name}: {n} stereo frames, {total / n * 1e3:.1f} ms CPU per frame (target "
          f"{TARGET_MS[tracker_name]:g}); OpenCV calls alone {floor / n * 1e3:.1f} ms; ratio "
          f"{total / max(floor, 1e-12):.2f}; Python glue {(total - floor) / n * 1e3:.1f} ms")  # fmt: skip
    for name, seconds in sorted(clock.seconds.items(), key=lambda kv: -kv[1]):
        print(f"    {name:32s} {seconds / n * 1e3:7.2f} ms")
    for name, seconds in numpy_clock.seconds.items():
        print(f"    {name:32s} {seconds / n * 1e3:7.2f} ms  (part of the glue)")
    return total / n, floor / n


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--euroc", help="EuRoC folder (default: shared V1_01_easy_head)")
    p.add_argument("--frames", type=int, default=95)
    p.add_argument("--trackers", nargs="+", default=["klt", "brisk"])
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="front-end setting override")
    args = p.parse_args()
    euroc = args.euroc or shared_data_dir() / "euroc" / "V1_01_easy_head"
    for name in args.trackers:
        measure(euroc, name, args.frames, args.set)


if __name__ == "__main__":
    main()
