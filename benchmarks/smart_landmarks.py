"""RI-FLS with anchored landmarks vs RI-FLS smart (``landmarks=smart``) on P2's torus: NEES and RMSE averaged over
the last 10 s (P2 Table 2 / Fig. 4's question: do smart factors worsen consistency?) and the engine's CPU time per
frame.

Simulates ``--runs`` torus streams of ``--duration`` s (seeds 0, 1, ...; P2's scene and noise, 40 landmarks per
image) into ``--out`` (kept, so a second call only re-runs the estimators), runs both variants on each with
``run_stream`` and prints the Monte Carlo summary (``slamlens.eval.monte_carlo_from_dirs``) per variant. The time is
``time.process_time`` around each engine call of a second, timing-only pass (less disturbed than wall time when
other jobs share the cores).
Single-threaded; times are of this machine and run, never asserted anywhere.

Run: .venv/bin/python benchmarks/smart_landmarks.py --out /tmp/smart_mc [--runs 6] [--duration 30]
"""

import argparse
import os
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from slamlens.estimators.runner import engine_for, run_stream, step_engine  # noqa: E402
from slamlens.eval import monte_carlo_from_dirs  # noqa: E402
from slamlens.io.stream import Stream  # noqa: E402
from slamlens.sim.torus import simulate_torus  # noqa: E402

VARIANTS = {"RI-FLS": [], "RI-FLS smart": ["landmarks=smart"]}


def engine_cpu_ms(stream_dir, overrides):
    """Mean CPU time [ms] of the engine's per-frame call on a stream."""
    stream = Stream.open(stream_dir)
    engine = engine_for(stream, "ri-fls", overrides)
    per_frame = []
    for frame in stream.frames():
        start = time.process_time()
        step_engine(engine, stream, frame)
        per_frame.append(time.process_time() - start)
    return 1e3 * float(np.mean(per_frame))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, required=True, help="folder for the streams and runs")
    parser.add_argument("--runs", type=int, default=6)
    parser.add_argument("--duration", type=float, default=30.0, help="seconds per torus stream")
    args = parser.parse_args()
    dirs, cpu = {k: [] for k in VARIANTS}, {k: [] for k in VARIANTS}
    for seed in range(args.runs):
        stream = args.out / f"torus_{seed}"
        if not (stream / "stream.yaml").is_file():
            simulate_torus(stream, seed=seed, duration=args.duration, progress=False)
        for label, overrides in VARIANTS.items():
            run_dir = args.out / f"{label.replace(' ', '_')}_{seed}"
            result = run_stream(stream, run_dir, "ri-fls", overrides, progress=False)
            cpu[label].append(engine_cpu_ms(stream, overrides))
            dirs[label].append(run_dir)
            print(f"seed {seed} {label}: {result.failure or 'ok'}, {cpu[label][-1]:.1f} ms/frame CPU", flush=True)
    print(f"\n{args.runs} torus runs of {args.duration:g} s; NEES averaged over the last 10 s (expected 3, 3, 6)")
    for label in VARIANTS:
        s = monte_carlo_from_dirs(dirs[label]).summary(last_seconds=10.0)
        print(f"{label:13s} successful {s['successful']}/{s['runs']}  NEES position {s['nees_position']:.2f} "
              f"orientation {s['nees_orientation']:.2f} pose {s['nees_pose']:.2f}  RMSE position "
              f"{s['rmse_position']:.3f} m orientation {s['rmse_orientation']:.2f} deg  "
              f"{np.mean(cpu[label]):.1f} ms/frame CPU")  # fmt: skip


if __name__ == "__main__":
    main()
