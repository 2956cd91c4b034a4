"""Peak memory of a long stereo replay: does the resident set of an ``fls`` run stay flat as the
sequence grows?

A built-in EuRoC-like stereo replay of ``--minutes`` (default 30) is simulated to a temporary folder (20 Hz or
``--rate``, 100 tracked landmarks per frame, 1 px noise; about 12 MB of stream per simulated minute at 20 Hz, the
size is printed), then the preset runs in a child process. Memory is read from ``/proc/<pid>/status`` (no
psutil): the parent samples VmRSS and VmHWM every ``--interval`` s over the child's life, and the child records
its own VmRSS and VmHWM at every 1 % of the frames and at the end. The table gives the peak while the frames are
processed (VmHWM at the last 1 % sample; it includes opening the stream, which loads imu.csv, parsed 10,000
rows at a time), the peak of the whole run (in runner mode it includes assembling the run folder at the end),
VmRSS at 25, 50, 75 and 100 % of the frames (100 % = after
the run), and the growth per 1000 frames over the second half of the run (least-squares slope, after the window
and the reading buffers have filled).

``--mode runner`` (default) is ``slamlens run``'s path (``slamlens.estimators.runner.run_stream``), which writes
every frame's state and 15x15 covariance to temporary files as it goes (``slamlens.io.run_writer``) and keeps
only the two per-frame times for timing.json: ``RECORD_BYTES_PER_FRAME`` bytes per frame of expected growth,
printed beside the measured one. ``--mode engine``
drives the engine alone (the same calls, nothing kept), so its growth is the estimator's own.
Outputs in ``--out``: memory_long_replay.md, .csv (summary), memory_samples.csv (the time series), .png.

Run: .venv/bin/python benchmarks/memory_long_replay.py --out results/memory [--minutes 30] [--mode runner|engine]
"""

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench_common import cell, save_figure, script_parser, simulate_builtin, write_table  # first: BLAS

import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from slamlens.io.tables import csv_text, write_text  # noqa: E402

# What run_stream keeps per frame until the end: two per-frame times for timing.json (Python floats, 32 B each
# incl. list slot). States and covariances go to disk frame by frame (before, they were kept: 2.2 kB per frame).
RECORD_BYTES_PER_FRAME = 2 * 32
FRACTIONS = (0.25, 0.5, 0.75, 1.0)
HEADER = ["mode", "preset", "minutes", "frames", "stream MB", "wall [min]", "peak during frames [MB]",
          "peak of the run [MB]", *[f"VmRSS at {int(100 * f)} % [MB]" for f in FRACTIONS], "growth [MB / 1000 frames]",
          "expected record growth [MB / 1000 frames]", "status"]  # fmt: skip


def status_kb(pid="self"):
    """``{"VmRSS": kB, "VmHWM": kB}`` from /proc/<pid>/status (empty once the process is gone)."""
    out = {}
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                key, _, value = line.partition(":")
                if key in ("VmRSS", "VmHWM"):
                    out[key] = int(value.split()[0])
    except (FileNotFoundError, ProcessLookupError):
        pass
    return out


def _sampled(frames, samples, every):
    """The frames of iterator ``frames``, appending (frame index, VmRSS kB, VmHWM kB) before every ``every``-th
    frame."""
    for frame in frames:
        if frame.index % every == 0:
            status = status_kb()
            samples.append((frame.index, status["VmRSS"], status["VmHWM"]))
        yield frame


def child_runner(stream_dir, run_dir, preset, samples, every):
    """run_stream with its frame iterator wrapped to sample VmRSS (the runner's code path unchanged)."""
    from slamlens.estimators.runner import run_stream
    from slamlens.io import stream as stream_module

    original = stream_module.Stream.frames
    stream_module.Stream.frames = lambda self, *a, **k: _sampled(original(self, *a, **k), samples, every)
    try:
        return run_stream(stream_dir, run_dir, preset, progress=True).failure
    finally:
        stream_module.Stream.frames = original


def child_engine(stream_dir, preset, samples, every):
    """The engine alone on the stream: the runner's per-frame calls (its helpers reused), nothing recorded."""
    from tqdm import tqdm

    from slamlens.estimators import runner
    from slamlens.io.stream import Stream

    stream = Stream.open(stream_dir)
    engine = runner.engine_for(stream, preset)
    try:
        for frame in tqdm(_sampled(stream.frames(), samples, every), total=len(stream), desc=preset, unit="frame"):
            runner.step_engine(engine, stream, frame)
    except runner.EstimatorFailure as exc:
        return str(exc)
    return ""


def child_main(stream_dir, run_dir, preset, mode, report):
    """The child process: run, then write the frame-indexed samples and the peak to ``report`` (JSON)."""
    from slamlens.io.stream import Stream

    frames = len(Stream.open(stream_dir))
    samples, every = [], max(1, frames // 100)
    if mode == "runner":
        failure = child_runner(stream_dir, run_dir, preset, samples, every)
    else:
        failure = child_engine(stream_dir, preset, samples, every)
    end = status_kb()
    # Peak while processing frames: VmHWM at the last 1 % sample, before the runner writes its run folder.
    frames_peak = samples[-1][2] if samples else end["VmHWM"]
    samples.append((frames, end["VmRSS"], end["VmHWM"]))
    write_text(report, json.dumps({"frames": frames, "samples": samples, "vmhwm_kb": end["VmHWM"],
                                   "vmhwm_frames_kb": frames_peak,
                                   "failure": failure}) + "\n")  # fmt: skip


def run_child(stream_dir, work, preset, mode, interval):
    """Start the child, sample its /proc status every ``interval`` s; returns (report dict, time samples)."""
    report = Path(work) / "child.json"
    command = [sys.executable, str(Path(__file__).resolve()), "--child", str(stream_dir), str(Path(work) / "run"),
               preset, mode, str(report)]  # fmt: skip
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    start = time.perf_counter()
    child = subprocess.Popen(command, env=env)
    timeline = []  # (seconds since start, VmRSS kB, VmHWM kB)
    while child.poll() is None:
        s = status_kb(child.pid)
        if "VmRSS" in s:
            timeline.append((time.perf_counter() - start, s["VmRSS"], s["VmHWM"]))
        time.sleep(interval)
    if child.returncode != 0:
        raise RuntimeError(f"the measured run exited with status {child.returncode} (command: {' '.join(command)})")
    return json.loads(report.read_text()), timeline, time.perf_counter() - start


def at_fractions(samples, frames):
    """VmRSS [MB] of the sample nearest to each fraction of the frames."""
    index = np.array([s[0] for s in samples], float)
    rss = np.array([s[1] for s in samples], float) / 1024
    return [float(rss[np.argmin(np.abs(index - f * frames))]) for f in FRACTIONS]


def growth_per_1000(samples, frames):
    """Least-squares slope of VmRSS [MB] against frames over the second half of the run, per 1000 frames (the
    last sample, after the run folder was written, left out)."""
    pts = np.array([s for s in samples[:-1] if s[0] >= frames / 2], float)
    if len(pts) < 2:
        return float("nan")
    return float(np.polyfit(pts[:, 0], pts[:, 1] / 1024, 1)[0] * 1000)


def folder_mb(path):
    return sum(f.stat().st_size for f in Path(path).iterdir() if f.is_file()) / 1e6


def plot(report, timeline, path, title):
    fig = Figure(figsize=(10, 4), layout="constrained")
    left, right = fig.subplots(1, 2)
    s = np.array(report["samples"][:-1], float)
    left.plot(s[:, 0], s[:, 1] / 1024, ".-")
    left.set_xlabel("frame")
    left.set_ylabel("VmRSS [MB]")
    left.set_title(f"child's VmRSS by frame ({title})", fontsize=9)
    if timeline:
        t = np.array(timeline, float)
        right.plot(t[:, 0] / 60, t[:, 1] / 1024, label="VmRSS")
        right.plot(t[:, 0] / 60, t[:, 2] / 1024, "--", label="VmHWM (peak so far)")
        right.legend(fontsize=8)
    right.set_xlabel("wall time [min]")
    right.set_ylabel("MB")
    right.set_title("sampled from /proc/<pid>/status by the parent", fontsize=9)
    for ax in (left, right):
        ax.grid(True, alpha=0.3)
    return save_figure(fig, path)


def main(argv=None):
    if argv is None and len(sys.argv) > 1 and sys.argv[1] == "--child":
        child_main(*sys.argv[2:7])
        return 0
    parser = script_parser(__doc__, "folder for the tables and the PNG")
    parser.add_argument("--minutes", type=float, default=30.0, help="simulated minutes (default 30)")
    parser.add_argument("--preset", default="fls", help="estimator preset (default fls)")
    parser.add_argument("--mode", choices=("runner", "engine"), default="runner",
                        help="runner: slamlens run's path (writes per-frame outputs as they come); engine: "
                        "the engine alone")  # fmt: skip
    parser.add_argument("--landmarks", type=int, default=100, help="tracked landmarks per frame (default 100)")
    parser.add_argument("--rate", type=float, default=20.0, help="stereo frame rate [Hz] (default 20)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--interval", type=float, default=1.0, help="parent's sampling period [s] (default 1)")
    parser.add_argument("--stream", type=Path, help="use this existing stream instead of simulating one")
    args = parser.parse_args(argv)
    if args.minutes <= 0 and args.stream is None:
        parser.error("--minutes must be positive")
    from slamlens.estimators.presets import PRESETS

    if args.preset not in PRESETS:
        parser.error(f"unknown preset {args.preset!r}: expected one of {', '.join(PRESETS)}")
    with tempfile.TemporaryDirectory(prefix="slamlens-memory-") as work:
        stream = args.stream
        if stream is None:
            stream = Path(work) / "stream"
            print(f"simulating {args.minutes:g} min of stereo replay ...", file=sys.stderr, flush=True)
            simulate_builtin(stream, 60.0 * args.minutes, args.landmarks, args.seed, args.rate, progress=True)
        size = folder_mb(stream)
        print(f"stream: {size:.0f} MB on disk; running {args.preset} ({args.mode}) in a child process",
              file=sys.stderr, flush=True)  # fmt: skip
        report, timeline, wall = run_child(stream, work, args.preset, args.mode, args.interval)
    frames = report["frames"]
    peak_mb = max(report["vmhwm_kb"], max((t[2] for t in timeline), default=0)) / 1024
    expected = RECORD_BYTES_PER_FRAME * 1000 / 2**20 if args.mode == "runner" else 0.0
    row = [args.mode, args.preset, cell(args.minutes, 2) if args.stream is None else None, frames, cell(size, 1),
           cell(wall / 60, 2), cell(report["vmhwm_frames_kb"] / 1024, 1), cell(peak_mb, 1),
           *[cell(v, 1) for v in at_fractions(report["samples"], frames)],
           cell(growth_per_1000(report["samples"], frames), 3), cell(expected, 3),
           "failed: " + report["failure"][:60] if report["failure"] else "ok"]  # fmt: skip
    comments = [f"Built-in stereo replay at {args.rate:g} Hz, {args.landmarks} landmarks/frame, 1 px noise, seed "
                f"{args.seed}; memory from /proc/<pid>/status of the child process running the preset. "
                f"Growth: least-squares slope over the second half of the frames."]  # fmt: skip
    markdown = write_table(args.out, "memory_long_replay", HEADER, [row], comments)
    write_text(args.out / "memory_samples.csv",
               csv_text(["seconds", "VmRSS_kB", "VmHWM_kB"], [list(t) for t in timeline],
                        comments=["parent's samples of the child's /proc/<pid>/status"]))  # fmt: skip
    plot(report, timeline, args.out / "memory_long_replay.png", f"{args.preset}, {args.mode}")
    print(markdown)
    print(f"written: {args.out / 'memory_long_replay.md'}, .csv, memory_samples.csv, .png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
