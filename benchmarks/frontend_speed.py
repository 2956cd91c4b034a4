"""CPU time per stereo frame of the two front ends on one core, with OpenCV's own calls timed alone as the floor.

Runs ``brisk`` and ``klt`` over the first ``--frames`` stereo pairs (default: all 95) of a EuRoC folder (default:
the shared real V1_01_easy_head), with OpenCV and numpy's BLAS on one thread. Every OpenCV call the trackers make
(BRISK detect+describe, histogram equalization or CLAHE, pyramidal LK, Shi-Tomasi, brute-force Hamming search,
PnP RANSAC and refinement) is wrapped and its CPU time (``time.process_time``) summed: that is the floor no Python
glue can go under. BRISK's sparse stereo matching (numpy) is timed too and shown as part of the glue. Prints per
configuration the CPU ms per frame, the OpenCV floor, the ratio, the split per call, and the target of issue 22
(KLT <= 8 ms, BRISK <= 25 ms). Image decoding (PNG) is outside the timed part, as it is outside a tracker.
``--set key=value`` changes a front-end setting of every configuration.

A configuration is ``TRACKER[:KEY=VALUE,...]`` (``--trackers klt brisk brisk:brisk_octaves=0``); with
``--rounds N`` the configurations are timed in turn N times and each one's median round is printed, with its CPU
time relative to the first configuration's (measured under the same load).

Run: ``.venv/bin/python benchmarks/frontend_speed.py [--euroc DIR] [--frames 95] [--trackers klt brisk ...]
[--set key=value] [--rounds 3]``"""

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
                "buildOpticalFlowPyramid", "Rodrigues", "equalizeHist")  # fmt: skip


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


def parse_config(text, common=()):
    """``tracker[:key=value,key=value]`` -> ``(label, tracker, overrides)``; ``common``: ``--set`` items for all."""
    tracker, _, rest = text.partition(":")
    overrides = [*common, *(item for item in rest.split(",") if item)]
    return text, tracker, overrides


def measure(sequence, pairs, tracker_name, overrides=()):
    """CPU seconds per frame: total, OpenCV floor, and the per-call and numpy splits (dicts of seconds per frame)."""
    rig = stereo_rig(*sequence.cameras)
    settings = FrontendSettings().with_overrides(overrides)
    clock, numpy_clock = Clock(), Clock()
    sparse = {name: getattr(descriptor_matching, name) for name in ("hamming", "_sparse_nearest")}
    originals = {name: getattr(cv2, name) for name in MODULE_CALLS if hasattr(cv2, name)}
    try:
        for name, fn in originals.items():
            setattr(cv2, name, clock.wrap(name, fn))
        tracker = make_tracker(tracker_name, rig, settings)
        for name, fn in sparse.items():
            setattr(descriptor_matching, name, numpy_clock.wrap("sparse Hamming matching (numpy)", fn))
        for attr, label in (("detector", tracker_name.upper()), ("_clahe", "CLAHE")):
            if getattr(tracker, attr, None) is not None:
                setattr(tracker, attr, TimedObject(getattr(tracker, attr), clock, label))
        t0 = time.process_time()
        for k, (left, right) in enumerate(pairs):
            tracker.process(int(sequence.images.t_ns[k]), left, right)
        total = time.process_time() - t0
    finally:
        for name, fn in originals.items():
            setattr(cv2, name, fn)
        for name, fn in sparse.items():
            setattr(descriptor_matching, name, fn)
    n = len(pairs)
    per_frame = {name: seconds / n for name, seconds in clock.seconds.items()}
    return total / n, sum(per_frame.values()), per_frame, {k: v / n for k, v in numpy_clock.seconds.items()}


def report(label, tracker_name, runs, reference_ms):
    """Prints the median round of ``runs`` (``measure`` results) and its split; returns its total ms."""
    total, floor, split, numpy_split = sorted(runs, key=lambda run: run[0])[len(runs) // 2]
    ms = total * 1e3
    versus = f"; {ms / reference_ms:.2f} x the first configuration" if reference_ms else ""
    print(f"{label}: {ms:.1f} ms CPU per stereo frame (target {TARGET_MS[tracker_name]:g}); OpenCV calls alone "
          f"{floor * 1e3:.1f} ms; ratio {total / max(floor, 1e-12):.2f}; Python glue {(total - floor) * 1e3:.1f} ms"
          f"{versus}")  # fmt: skip
    for name, seconds in sorted(split.items(), key=lambda kv: -kv[1]):
        print(f"    {name:32s} {seconds * 1e3:7.2f} ms")
    for name, seconds in numpy_split.items():
        print(f"    {name:32s} {seconds * 1e3:7.2f} ms  (part of the glue)")
    return ms


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--euroc", help="EuRoC folder (default: shared V1_01_easy_head)")
    p.add_argument("--frames", type=int, default=95)
    p.add_argument("--trackers", nargs="+", default=["klt", "brisk"], metavar="TRACKER[:KEY=VALUE,...]",
                   help="configurations to time, e.g. brisk brisk:brisk_octaves=0")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="front-end setting override (all)")
    p.add_argument("--rounds", type=int, default=1, help="interleaved rounds over all configurations; the median "
                   "round of each is reported (a shared machine's load changes from minute to minute)")
    args = p.parse_args()
    if args.rounds < 1 or args.frames < 1:
        p.error("--rounds and --frames must be at least 1")
    euroc = args.euroc or shared_data_dir() / "euroc" / "V1_01_easy_head"
    sequence = read_euroc(euroc)
    rig = stereo_rig(*sequence.cameras)
    configs = [parse_config(text, args.set) for text in args.trackers]
    for _, tracker, overrides in configs:
        try:
            FrontendSettings().with_overrides(overrides)  # a bad setting fails before any timing
        except ValueError as exc:
            p.error(str(exc))
        if tracker not in TARGET_MS:
            p.error(f"unknown tracker {tracker!r} (expected one of {', '.join(TARGET_MS)})")
    min_std = FrontendSettings().min_image_std
    pairs = [load_stereo_pair(sequence.images.left[k], sequence.images.right[k], rig, min_std)
             for k in range(min(args.frames, len(sequence.images)))]  # fmt: skip
    runs = {label: [] for label, _, _ in configs}
    for _ in range(args.rounds):
        for label, tracker, overrides in configs:
            runs[label].append(measure(sequence, pairs, tracker, overrides))
    print(f"{len(pairs)} stereo frames of {euroc}, median of {args.rounds} interleaved round(s)")
    reference = None
    for label, tracker, _ in configs:
        ms = report(label, tracker, runs[label], reference)
        reference = reference or ms


if __name__ == "__main__":
    main()
