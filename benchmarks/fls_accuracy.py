"""fls / ri-fls accuracy against GTSAM's IncrementalFixedLagSmoother on P2's monocular torus: ATE
(posyaw), NEES over the last 10 s and per-frame median back-end time, averaged over seeds, per variant (a
preset with ``--set``-style overrides).

Simulates ``--seeds`` torus streams of ``--duration`` s into ``--out`` (kept, so a second call only re-runs the
back ends). Single-threaded; times are of this machine and run, never asserted anywhere.

Run: .venv/bin/python benchmarks/fls_accuracy.py --out /tmp/fls_acc [--seeds 0,1,2,3,4,5] [--duration 30]
[--last 10] [--variants "fls,swf landmark_model=inverse_depth,..."] (a label not named below is a preset and its
overrides: docs/consistency.md's SWF study uses that)
Measured (6 x 30 s, one run on the shared 2-core machine; ms are per-frame medians, loaded and noisy):

| variant | ATE [m] | NEES pos / ori / pose | ms/frame |
|---|---|---|---|
| gtsam-inc-fls | 0.0567 | 2.41 / 2.49 / 5.30 | 7.83 |
| fls (preset: reanchor, horizon_after_update) | 0.0655 | 2.57 / 2.61 / 5.60 | 4.41 |
| fls horizon_after_update=false (the earlier preset) | 0.0681 | 2.49 / 2.48 / 5.73 | 3.54 |
| fls reanchor=false | 0.0688 | 2.50 / 2.44 / 5.70 | 2.65 |
| fls reanchor_in_prior | 0.0662 | 3.64 / 3.55 / 7.52 | 7.54 |
| ri-fls (preset) | 0.0656 | 2.95 / 2.62 / 5.61 | 4.28 |
| ri-fls horizon_after_update=false (the earlier preset) | 0.0681 | 2.99 / 2.46 / 5.72 | 4.03 |
| ri-fls reanchor=false | 0.0688 | 2.93 / 2.43 / 5.68 | 1.73 |
| ri-fls reanchor_in_prior | 0.0661 | 4.36 / 3.51 / 7.47 | 7.32 |
| ri-fls world_point fej | 0.0657 | 4.32 / 3.45 / 7.40 | 7.04 |

horizon_after_update applies the 1 s horizon as GTSAM's IncrementalFixedLagSmoother does (update, then marginalize
what is older than the lag: 12 states per update at 10 Hz, not 11). Keeping landmarks alive past their anchors
inside the prior (reanchor_in_prior, or world points, both like GTSAM's points) gains 1 mm but makes NEES
overconfident and doubles the time. The remaining gap to GTSAM (16 %) is not explained by track length at insertion
(GTSAM with min_track_length=2: 0.0570 m) nor by its relinearization threshold (0.01: 0.0566 m). Nor by the
horizon: on seed 0, ri-fls with nothing marginalized (horizon_s=1000, causal estimates) has 0.0686 m where
gtsam-isam2 has 0.0632 m and gtsam-inc-fls 0.0630 m (ri-fls: 0.0727 m, 3 s horizon 0.0674 m). About half of the
gap is upstream of the marginalization (the measurements used, their models or the per-frame solve); the batch
preset's 0.058 m is of its smoothed trajectory, not comparable.
"""

import argparse
from pathlib import Path

from backends import BACKENDS, measure  # first: pins numpy's BLAS to one thread (bench_common)

import numpy as np

from slamlens.estimators.runner import run_stream
from slamlens.eval import monte_carlo_from_dirs
from slamlens.eval.association import associate_indices
from slamlens.io.run_output import read_run_output
from slamlens.lie import rotation_logs, rotations_from_quaternions
from slamlens.sim.torus import simulate_torus

# label -> (back end or preset, overrides)
VARIANTS = {
    "gtsam-inc-fls": ("gtsam-inc-fls", []),
    "fls": ("fls", []),
    "fls horizon_after_update=false": ("fls", ["horizon_after_update=false"]),
    "fls reanchor=false": ("fls", ["reanchor=false"]),
    "fls reanchor_in_prior": ("fls", ["reanchor_in_prior=true"]),
    "ri-fls": ("ri-fls", []),
    "ri-fls horizon_after_update=false": ("ri-fls", ["horizon_after_update=false"]),
    "ri-fls reanchor=false": ("ri-fls", ["reanchor=false"]),
    "ri-fls reanchor_in_prior": ("ri-fls", ["reanchor_in_prior=true"]),
    "ri-fls world_point fej": ("ri-fls", ["landmark_model=world_point", "fej=true"]),
    "ri-fls prior_jacobian=exact": ("ri-fls", ["prior_jacobian=exact"]),
    "fej-fls": ("fej-fls", []),
}


def parse_variant(label):
    """A named variant above, or ``PRESET key=value ...`` (any preset or GTSAM peer with --set-style overrides)."""
    if label in VARIANTS:
        return VARIANTS[label]
    backend, *overrides = label.split()
    bad = [o for o in overrides if "=" not in o]
    if bad:
        raise SystemExit(f"--variants: '{label}': expected 'PRESET key=value ...', got '{bad[0]}'")
    return backend, overrides


def run_variant(label, backend, overrides, streams, out, last_seconds):
    """Mean ATE [m], NEES summary (with ``rmse_yaw`` [deg]: the world-z axis of the orientation error, the
    unobservable one, over the last seconds) and mean per-frame median [ms] of one variant over the streams."""
    ates, medians, dirs = [], [], []
    for seed, stream in streams.items():
        run_dir = out / f"{label.replace(' ', '_')}_{seed}"
        if backend in BACKENDS and backend.startswith("gtsam"):
            row = measure(backend, stream, run_dir, {"covariance": True})
        else:
            BACKENDS[label] = lambda _name, s, o, _settings, b=backend, ov=overrides: run_stream(s, o, b, ov, progress=False)
            row = measure(label, stream, run_dir, {})
        if row["status"] != "ok":
            raise RuntimeError(f"{label} on seed {seed}: {row['message']}")
        ates.append(row["ate_m"])
        medians.append(row["per_frame"]["median_ms"])
        dirs.append(run_dir)
    summary = monte_carlo_from_dirs(dirs).summary(last_seconds=last_seconds)
    summary["rmse_yaw"] = float(np.sqrt(np.mean(np.concatenate([world_yaw_errors(d, last_seconds) for d in dirs])**2)))
    return float(np.mean(ates)), summary, float(np.mean(medians))


def world_yaw_errors(run_dir, last_seconds):
    """World-z components [deg] of Log(R_true R_est^T) at the run's states of its last seconds: the yaw error,
    computed from the states, so it is the same quantity whatever chart a run's covariance is in (in the
    traditional_local chart the error's z axis is the body's, not yaw)."""
    run = read_run_output(run_dir)
    i_truth, i_est = associate_indices(run.groundtruth.t, run.states.t)
    R_true = rotations_from_quaternions(run.groundtruth.q_wxyz[i_truth])
    R_est = rotations_from_quaternions(run.states.q_wxyz[i_est])
    t = run.states.t[i_est]
    last = t >= t[-1] - last_seconds
    return np.degrees(rotation_logs(R_true[last] @ np.transpose(R_est[last], (0, 2, 1)))[:, 2])


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, required=True, help="folder for the streams and runs")
    parser.add_argument("--seeds", default="0,1,2,3,4,5")
    parser.add_argument("--duration", type=float, default=30.0, help="seconds per torus stream")
    parser.add_argument("--variants", default=",".join(VARIANTS),
                        help="comma-separated labels: the named ones (default: all), or 'PRESET key=value ...'")
    parser.add_argument("--last", type=float, default=10.0, help="NEES averaged over the last S seconds")
    args = parser.parse_args()
    streams = {}
    for seed in (int(s) for s in args.seeds.split(",")):
        streams[seed] = args.out / f"torus_{seed}"
        if not (streams[seed] / "stream.yaml").is_file():
            simulate_torus(streams[seed], seed=seed, duration=args.duration, progress=False)
    variants = [(label, *parse_variant(label)) for label in (v.strip() for v in args.variants.split(","))]
    print(f"{len(streams)} torus runs of {args.duration:g} s; NEES over the last {args.last:g} s (expected 3 / 3 / 6)")
    print("| variant | ATE [m] | RMSE pos [m] | RMSE ori [deg] | RMSE yaw [deg] | NEES pos | NEES ori | NEES pose "
          "| median ms/frame |\n|---|---|---|---|---|---|---|---|---|")
    for label, backend, overrides in variants:
        ate, s, ms = run_variant(label, backend, overrides, streams, args.out, args.last)
        print(f"| {label} | {ate:.4f} | {s['rmse_position']:.4f} | {s['rmse_orientation']:.3f} | {s['rmse_yaw']:.3f} "
              f"| {s['nees_position']:.2f} | {s['nees_orientation']:.2f} | {s['nees_pose']:.2f} | {ms:.2f} |",
              flush=True)


if __name__ == "__main__":
    main()
