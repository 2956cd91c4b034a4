"""How the back end's cost grows: per-frame engine time against landmarks per frame, window
size and, for ``batch``, trajectory length, with the complexity expected beside the exponent measured.

Three sweeps on built-in EuRoC-like stereo replays (20 Hz, 1 px noise; ``slamlens.sim.euroc_replay``):

- landmarks: ``swf`` and ``fls`` on streams with L tracked landmarks per frame. Landmarks are Schur-eliminated
  in 3x3 blocks before the pose system is solved, whose size does not depend on L: O(L) per frame, expected for
  ``fls`` (its anchored landmarks are marginalized with their anchor state). ``swf`` keeps world-point landmarks,
  and marginalizing its oldest state leaves a prior coupling every landmark that state saw (a dense 3L x 3L
  block), which the solve cannot eliminate block by block: expected O(L^2) to O(L^3).
- window: ``swf`` with ``window=n`` and ``fls`` with ``horizon_s=n / rate`` (n states) at fixed L. Forming the
  reduced (Schur) pose system costs O(L n^2) (a landmark seen from m <= n states fills an m x m block) and its
  dense Cholesky O((15 n)^3): expected exponent between 2 and 3 (1 for the residual evaluation alone).
- length: ``batch`` (nothing marginalized, one GN step per frame) on one stream; the per-frame time at k states
  is taken over the frames just before k. The replay's room is revisited: its landmarks are seen by states far
  apart in time, and eliminating them fills the whole reduced system (O(n^3), n = 15 k). Above ``dense_limit``
  the landmarks of widest span stay in the reduced system, each placed after its last observer
  (solve/ordering.hpp long_span_landmarks, keep_in_reduced; a room landmark seen until the newest frame lands
  last): the time-ordered states keep a band b and each of the k_L kept landmarks adds 3 envelope columns as
  tall as its span, full height for the room's, O(n b^2 + k_L n^2) per frame, k_L bounded by the room's
  landmarks: expected exponent between 1 and 2. Without revisits (P2's torus: tracks end, a new id each) the
  kept columns are short and a frame is O(n b^2): exponent 1.

Time per frame is the engine's own (``backend_seconds`` of the run folder's timing.json, inside C++). Frames
while the window is filling are left out of the landmark and window sweeps. The measured exponent is the
least-squares slope of log(median) against log(size); sizes are the observed means (observations per frame)
for the landmark sweep. Outputs in ``--out``: scaling.md, scaling.csv, scaling.png. Single-threaded; the times
are of this machine and run, never asserted.

Run: .venv/bin/python benchmarks/scaling.py --out results/scaling [--landmarks 50,100,200,400]
     [--windows 5,10,20,40] [--lengths 20,40,80,160] [--frames 30]
"""

import argparse
import sys
import tempfile
from pathlib import Path

from bench_common import (cell, log_log_slope, observations_per_frame, run_preset, save_figure,  # first: BLAS
                          script_parser, simulate_builtin, time_stats, write_table)  # fmt: skip

import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from tqdm import tqdm  # noqa: E402

# (sweep, preset) -> (expected complexity, expected exponent range) printed beside the measurement.
EXPECTED = {
    ("landmarks", "fls"): ("O(L)", (1.0, 1.0)),  # 3x3 landmark Schur blocks; the pose system does not depend on L
    ("landmarks", "swf"): ("O(L^2)-O(L^3)", (2.0, 3.0)),  # + the dense landmark block of the marginalization prior
    ("window", "swf"): ("O(L n^2) + O(n^3)", (2.0, 3.0)),  # Schur fill of the reduced system + its dense Cholesky
    ("window", "fls"): ("O(L n^2) + O(n^3)", (2.0, 3.0)),
    ("length", "batch"): ("O(n b^2 + k_L n^2)", (1.0, 2.0)),  # band + the kept (room) landmarks' columns
}
SWEEPS = ("landmarks", "window", "length")
HEADER = ["sweep", "preset", "size", "observations/frame", "frames timed", "median [ms]", "p90 [ms]",
          "expected", "expected exponent", "measured exponent", "ATE [m]", "failure"]  # fmt: skip


def sizes(text):
    values = sorted({int(v) for v in text.split(",") if v.strip()})
    if not values or values[0] <= 0:
        raise argparse.ArgumentTypeError(f"expected positive integers separated by commas, got {text!r}")
    return values


class Sweeps:
    """Runs the sweeps into ``work`` (streams and run folders), collecting one row per measurement."""

    def __init__(self, work, args):
        self.work, self.args = Path(work), args
        self.rows = []  # dicts: sweep, preset, size, obs, stats, ate, failure
        self.bar = tqdm(total=self.total_runs(), desc="scaling", unit="run", disable=args.quiet)

    def total_runs(self):
        a = self.args
        return 2 * len(a.landmarks) + 2 * len(a.windows) + (1 if a.lengths else 0)

    def stream(self, name, duration, landmarks):
        path = self.work / f"stream-{name}"
        counts = simulate_builtin(path, duration, landmarks, seed=self.args.seed, frame_rate=self.args.rate)
        return path, observations_per_frame(counts)

    def measure(self, sweep, preset, size, stream, obs, overrides, skip, frames):
        run = run_preset(stream, self.work / f"run-{sweep}-{preset}-{size}", preset, overrides,
                         max_frames=skip + frames)  # fmt: skip
        self.add(sweep, preset, size, obs, run.backend_seconds[skip:], run.ate_m, run.failure)

    def add(self, sweep, preset, size, obs, seconds, ate, failure):
        self.rows.append({"sweep": sweep, "preset": preset, "size": size, "obs": obs, "n": len(seconds),
                          "stats": time_stats(seconds), "ate": ate, "failure": failure})  # fmt: skip
        self.bar.update(1)

    def fill_frames(self, states):
        return int(np.ceil(states)) + 2  # the window is full from here on

    def landmarks(self):
        a = self.args
        fls_states = self.args.horizon * a.rate
        skip = self.fill_frames(max(10, fls_states))  # swf's default window is 10
        for L in a.landmarks:
            stream, obs = self.stream(f"L{L}", (skip + a.frames + 1) / a.rate, L)
            for preset in ("swf", "fls"):
                self.measure("landmarks", preset, L, stream, obs, [], skip, a.frames)

    def window(self):
        a = self.args
        skip = self.fill_frames(max(a.windows))
        stream, obs = self.stream("window", (skip + a.frames + 1) / a.rate, a.window_landmarks)
        for n in a.windows:
            self.measure("window", "swf", n, stream, obs, [f"window={n}"], skip, a.frames)
            self.measure("window", "fls", n, stream, obs, [f"horizon_s={n / a.rate:.6g}"], skip, a.frames)

    def length(self):
        a = self.args
        if not a.lengths:
            return
        longest = max(a.lengths)
        stream, obs = self.stream("length", (longest + 1) / a.rate, a.batch_landmarks)
        run = run_preset(stream, self.work / "run-length-batch", "batch", [], max_frames=longest)
        self.bar.update(1)
        for k in a.lengths:
            span = max(3, k // 8)  # the frames just before k states: k - span .. k - 1
            seconds = run.backend_seconds[max(0, k - span):k]
            self.rows.append({"sweep": "length", "preset": "batch", "size": k, "obs": obs, "n": len(seconds),
                              "stats": time_stats(seconds), "ate": run.ate_m, "failure": run.failure})  # fmt: skip


def exponents(rows):
    """(sweep, preset) -> measured exponent of the median time against size (observations for landmarks)."""
    out = {}
    for key in {(r["sweep"], r["preset"]) for r in rows}:
        group = [r for r in rows if (r["sweep"], r["preset"]) == key and r["stats"]]
        x = [r["obs"] if key[0] == "landmarks" else r["size"] for r in group]
        out[key] = log_log_slope(x, [r["stats"]["median_ms"] for r in group])
    return out


def table_rows(rows):
    slopes = exponents(rows)
    out = []
    for r in rows:
        text, (lo, hi) = EXPECTED[(r["sweep"], r["preset"])]
        s = r["stats"] or {}
        out.append([r["sweep"], r["preset"], r["size"], cell(r["obs"], 1), r["n"], cell(s.get("median_ms")),
                    cell(s.get("p90_ms")), text, f"{lo:g}" if lo == hi else f"{lo:g}-{hi:g}",
                    cell(slopes[(r["sweep"], r["preset"])], 2), cell(r["ate"], 4),
                    r["failure"][:60] or None])  # fmt: skip
    return out


def plot(rows, path):
    sweeps = [s for s in SWEEPS if any(r["sweep"] == s for r in rows)]
    fig = Figure(figsize=(4.5 * len(sweeps), 4.0), layout="constrained")
    labels = {"landmarks": "observations per frame", "window": "window size n [states]",
              "length": "trajectory length [states]"}  # fmt: skip
    for ax, sweep in zip(fig.subplots(1, len(sweeps), squeeze=False)[0], sweeps):
        group_presets = list(dict.fromkeys(r["preset"] for r in rows if r["sweep"] == sweep and r["stats"]))
        for preset in group_presets:  # expected slopes drawn (dashed) through each preset's first point
            group = [r for r in rows if (r["sweep"], r["preset"]) == (sweep, preset) and r["stats"]]
            if not group:
                continue
            x = np.array([r["obs"] if sweep == "landmarks" else r["size"] for r in group], float)
            median = np.array([r["stats"]["median_ms"] for r in group])
            p90 = np.array([r["stats"]["p90_ms"] for r in group])
            (line,) = ax.loglog(x, median, "o-", label=f"{preset} median")
            ax.loglog(x, p90, "^:", color=line.get_color(), alpha=0.6, label=f"{preset} p90")
            for k in sorted(set(EXPECTED[(sweep, preset)][1])):
                ax.loglog(x, median[0] * (x / x[0]) ** k, "--", color=line.get_color(), lw=0.8, alpha=0.5)
                ax.annotate(f"x^{k:g}", (x[-1], median[0] * (x[-1] / x[0]) ** k), fontsize=8,
                            color=line.get_color())  # fmt: skip
        ax.set_xlabel(labels[sweep])
        ax.set_ylabel("engine time per frame [ms]")
        expected = ", ".join(f"{p} {EXPECTED[(sweep, p)][0]}" for p in group_presets)
        ax.set_title(f"{sweep}: expected {expected} (dashed)", fontsize=8)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    return save_figure(fig, path)


def main(argv=None):
    parser = script_parser(__doc__, "folder for scaling.md, scaling.csv, scaling.png")
    parser.add_argument("--landmarks", type=sizes, default=[50, 100, 200, 400],
                        help="landmarks per frame of the landmark sweep (default 50,100,200,400)")  # fmt: skip
    parser.add_argument("--windows", type=sizes, default=[5, 10, 20, 40],
                        help="window sizes in states of the window sweep (default 5,10,20,40)")  # fmt: skip
    parser.add_argument("--lengths", type=sizes, default=[20, 40, 80, 160],
                        help="trajectory lengths in states of the batch sweep (default 20,40,80,160)")  # fmt: skip
    parser.add_argument("--frames", type=int, default=30, help="frames timed per measurement after the window "
                        "is full (default 30)")  # fmt: skip
    parser.add_argument("--window-landmarks", type=int, default=100, help="landmarks per frame, window sweep")
    parser.add_argument("--batch-landmarks", type=int, default=50, help="landmarks per frame, batch sweep")
    parser.add_argument("--rate", type=float, default=20.0, help="frame rate [Hz] (default 20, EuRoC's)")
    parser.add_argument("--horizon", type=float, default=1.0, help="fls horizon [s] in the landmark sweep")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    if args.frames < 1:
        parser.error("--frames must be at least 1")
    with tempfile.TemporaryDirectory(prefix="slamlens-scaling-") as work:
        sweeps = Sweeps(work, args)
        sweeps.landmarks()
        sweeps.window()
        sweeps.length()
        sweeps.bar.close()
    rows = table_rows(sweeps.rows)
    comments = [f"Engine time per frame (C++ only, timing.json backend_seconds) on built-in stereo replays at "
                f"{args.rate:g} Hz, 1 px noise, seed {args.seed}; {args.frames} frames timed after the window is "
                f"full; measured exponent = log-log slope of the median. Window sweep at {args.window_landmarks} "
                f"landmarks/frame, batch at {args.batch_landmarks}. Single-threaded."]  # fmt: skip
    markdown = write_table(args.out, "scaling", HEADER, rows, comments)
    plot(sweeps.rows, args.out / "scaling.png")
    print(markdown)
    print(f"written: {args.out / 'scaling.md'}, scaling.csv, scaling.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
