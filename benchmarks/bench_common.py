"""Helpers shared by the benchmark scripts in this folder: simulate a stream, run a preset on it and summarize its
per-frame times and ATE, fit a log-log slope, and write a result table (Markdown + CSV) and a PNG atomically.

Import it first: it pins numpy's BLAS to one thread (the benchmarks are single-threaded) before numpy loads.
Scripts run as ``python benchmarks/x.py`` find it on ``sys.path``; tests loading a script by file path put this
folder on ``sys.path`` first.
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # single-threaded throughout, numpy's BLAS included

import time  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from slamlens.io.atomic import atomic_write  # noqa: E402
from slamlens.io.tables import csv_text, markdown_table, write_text  # noqa: E402

IMU_RATE = 200.0  # Hz, the replay simulator's synthetic IMU (ReplayConfig.imu_rate)


def frame_every(frame_rate, imu_rate=IMU_RATE):
    """IMU samples per frame for ``frame_rate`` Hz; the rate must divide the IMU rate."""
    every = imu_rate / float(frame_rate)
    if frame_rate <= 0 or abs(every - round(every)) > 1e-9:
        raise ValueError(f"frame rate {frame_rate} Hz must divide the IMU rate {imu_rate:g} Hz")
    return int(round(every))


def replay_config(duration, landmarks, frame_rate=20.0, **fields):
    """The euroc-replay simulator's settings: ``duration`` s, ``landmarks`` tracked per frame, stereo at
    ``frame_rate`` Hz, 1 px noise (ReplayConfig's defaults for everything else unless given in ``fields``)."""
    from slamlens.sim.euroc_replay import ReplayConfig

    return ReplayConfig(duration=duration, target_per_frame=int(landmarks), frame_every=frame_every(frame_rate),
                        **fields)  # fmt: skip


def simulate_builtin(out_dir, duration, landmarks, seed=0, frame_rate=20.0, progress=False):
    """The built-in EuRoC-like stereo replay (no data files) into ``out_dir``; returns the simulator's counts."""
    from slamlens.sim.euroc_replay import simulate_builtin_replay

    config = replay_config(duration, landmarks, frame_rate)
    return simulate_builtin_replay(out_dir, seed=seed, duration=duration, config=config, progress=progress)


def observations_per_frame(counts):
    """Mean tracked observations per frame of a simulator's counts."""
    return counts["observations"] / max(counts["frames"], 1)


@dataclass
class PresetRun:
    """One preset run: per-frame times (wall: the engine call with Python; backend: inside the C++ engine, what
    the engine itself measures), ATE translation RMSE without alignment (NaN without ground truth), the
    failure message ("" if none), and the wall and process-CPU seconds of the whole run."""

    wall_seconds: np.ndarray
    backend_seconds: np.ndarray
    ate_m: float
    failure: str
    run_wall: float
    run_cpu: float


def run_preset(stream_dir, out_dir, preset, overrides=(), max_frames=None, progress=False):
    """Run ``preset`` (``key=value`` overrides) with ``slamlens.estimators.runner.run_stream`` and read back its
    run folder. The ATE is taken without alignment: every preset starts from the stream's prior, so drift is not
    hidden."""
    from slamlens.estimators.runner import run_stream
    from slamlens.eval import absolute_trajectory_error
    from slamlens.io.run_output import read_run_output

    wall, cpu = time.perf_counter(), time.process_time()
    result = run_stream(stream_dir, out_dir, preset, list(overrides), progress=progress, max_frames=max_frames)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    run = read_run_output(out_dir)
    t0 = run.info.get("t0_ns", 0) or 0
    ate = float("nan")
    if run.states is not None and run.groundtruth is not None and len(run.states.t_ns) > 1:
        ref, est = run.groundtruth.trajectory(t0), run.states.trajectory(t0)
        ate = absolute_trajectory_error(ref, est, "none").translation_rmse_m
    backend = np.asarray(run.timing.get("backend_seconds", []), dtype=float)
    return PresetRun(np.asarray(result.per_frame_seconds, dtype=float), backend, ate, result.failure, wall, cpu)


def time_stats(seconds):
    """``{"median_ms", "p90_ms", "total_s"}`` of per-frame seconds, or None for none."""
    if seconds is None or len(seconds) == 0:
        return None
    values = np.asarray(seconds, dtype=float)
    return {"median_ms": 1e3 * float(np.median(values)), "p90_ms": 1e3 * float(np.percentile(values, 90)),
            "total_s": float(values.sum())}  # fmt: skip


def log_log_slope(x, y):
    """Least-squares slope of log y against log x: the measured exponent k of y ~ x^k (NaN with fewer than
    two positive points)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    keep = (x > 0) & (y > 0) & np.isfinite(x) & np.isfinite(y)
    if np.unique(x[keep]).size < 2:
        return float("nan")
    return float(np.polyfit(np.log(x[keep]), np.log(y[keep]), 1)[0])


def write_table(out_dir, stem, header, rows, comments=()):
    """``stem.md`` (comments as a paragraph above a Markdown table) and ``stem.csv`` (comments as ``#`` lines)
    in ``out_dir``, each written atomically. Returns the Markdown text."""
    out_dir = Path(out_dir)
    markdown = "".join(f"{line}\n" for line in comments) + ("\n" if comments else "") + markdown_table(header, rows)
    write_text(out_dir / f"{stem}.md", markdown)
    write_text(out_dir / f"{stem}.csv", csv_text(header, rows, comments=comments))
    return markdown


def add_stream_source(parser):
    """--stream DIR or --torus SECONDS (with --seed): the measurement stream a benchmark runs on."""
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--stream", type=Path, help="measurement stream directory")
    source.add_argument("--torus", type=float, metavar="SECONDS", help="simulate P2's torus for SECONDS first")
    parser.add_argument("--seed", type=int, default=0, help="torus seed (default 0)")


def stream_source(args, work):
    """The stream add_stream_source's arguments name (a torus is simulated into ``work``), and its description."""
    if args.stream is not None:
        return args.stream, str(args.stream)
    from slamlens.sim.torus import simulate_torus

    stream = Path(work) / "torus-stream"
    simulate_torus(stream, seed=args.seed, duration=args.torus, progress=False)
    return stream, f"P2 torus, {args.torus:g} s, seed {args.seed}"


def save_figure(fig, path):
    """A matplotlib Figure (object API, Agg canvas) as a PNG, atomically."""
    with atomic_write(path, "wb") as f:
        fig.savefig(f, format="png", dpi=120)
    return Path(path)


def cell(value, digits=3):
    """A float rounded for a table (None and NaN stay missing)."""
    if value is None or (isinstance(value, float) and not np.isfinite(value)):
        return None
    return round(float(value), digits)


def script_parser(doc, out_help):
    """A script's ArgumentParser: its docstring's first paragraph as description, the rest as epilog, and the
    required ``--out`` folder."""
    import argparse

    parser = argparse.ArgumentParser(description=doc.split("\n\n")[0], epilog=doc.split("\n\n", 1)[1],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    parser.add_argument("--out", type=Path, required=True, help=out_help)
    return parser
