"""Micro-benchmark of the engine's two moves (P1 Alg. 3 and Alg. 4) on a window-sized problem.

10 Pose variables (T_WB, traditional global chart) with priors + 200 Point3 landmarks, each observed from 5 random
poses through the 3-D relative-position residual (a stand-in: the camera reprojection residual is
not on this branch). Times one Gauss-Newton step (landmarks Schur-eliminated, dense reduced system; and the
alternatives), one marginalization of the oldest pose, and one MSCKF-style marginalization of 20 landmarks.
Median wall time over repeats; single thread. Run: .venv/bin/python benchmarks/core_step.py
"""

import argparse
import statistics
import time

import numpy as np

from slamlens import lie
from slamlens.cost import Problem, pose_storage
from slamlens.solve import Solver


def build(n_poses, n_landmarks, n_obs, seed=0):
    rng = np.random.default_rng(seed)
    p = Problem()
    for i in range(n_poses):
        R = np.asarray(lie.so3_exp(0.1 * rng.normal(size=3)))
        t = np.array([0.5 * i, 0.0, 0.0])
        p.add_variable(i, "pose", pose_storage(R, t + 0.01 * rng.normal(size=3)))
        p.add_prior(i, pose_storage(R, t), 10.0 * np.eye(6))
    for j in range(n_landmarks):
        f = rng.uniform([-5, -5, 2], [10, 5, 8])
        lid = 1000 + j
        p.add_variable(lid, "point3", f + 0.05 * rng.normal(size=3))
        for i in rng.choice(n_poses, size=n_obs, replace=False):
            R = p.value(int(i))[:9].reshape(3, 3, order="F")
            z = R.T @ (f - p.value(int(i))[9:]) + 0.01 * rng.normal(size=3)
            p.add_residual("relative_position", [int(i), lid], z=z, sqrt_information=100.0 * np.eye(3))
    return p


def median_ms(fn, repeats, setup=None):
    times = []
    for _ in range(repeats):
        arg = setup() if setup else None
        t0 = time.perf_counter()
        fn(arg)
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--poses", type=int, default=10)
    parser.add_argument("--landmarks", type=int, default=200)
    parser.add_argument("--observations", type=int, default=5)
    parser.add_argument("--repeats", type=int, default=20)
    args = parser.parse_args()

    rows = []
    configs = [
        ("GN step, landmark Schur + dense Cholesky", dict(schur_landmarks=True)),
        ("GN step, landmark Schur + sparse LDLT", dict(schur_landmarks=True, dense_limit=0)),
        ("GN step, no Schur, sparse LDLT", dict(schur_landmarks=False, dense_limit=0)),
        ("GN step, no Schur, dense Cholesky", dict(schur_landmarks=False, dense_limit=100000)),
    ]
    for name, options in configs:
        p = build(args.poses, args.landmarks, args.observations)
        solver = Solver(**options)
        solver.gn_step(p)  # warm-up: buffers and ordering cache
        rows.append((name, median_ms(lambda _: solver.gn_step(p), args.repeats)))

    solver = Solver()
    problem_for = lambda: build(args.poses, args.landmarks, args.observations)  # noqa: E731
    rows.append(("marginalize oldest pose (prior on its landmarks)",
                 median_ms(lambda p: solver.marginalize(p, [0]), max(3, args.repeats // 4), problem_for)))
    n_features = min(20, args.landmarks)
    rows.append((f"marginalize {n_features} landmarks (MSCKF update)",
                 median_ms(lambda p: solver.marginalize(p, list(range(1000, 1000 + n_features))),
                           max(3, args.repeats // 4), problem_for)))
    p = build(args.poses, args.landmarks, args.observations)
    rows.append(("covariance of the newest pose", median_ms(lambda _: solver.covariance(p, [args.poses - 1]),
                                                            args.repeats)))

    n_res = p.num_residuals
    print(f"configuration: {args.poses} poses (6-dof) + {args.landmarks} point3 landmarks x {args.observations} "
          f"observations = {n_res} residuals, {6 * args.poses + 3 * args.landmarks} unknowns; "
          f"relative_position residual (no camera reprojection residual in this branch); median of {args.repeats} repeats")
    width = max(len(r[0]) for r in rows)
    print(f"{'operation':<{width}}  {'time [ms]':>10}")
    print(f"{'-' * width}  {'-' * 10}")
    for name, ms in rows:
        print(f"{name:<{width}}  {ms:>10.3f}")


if __name__ == "__main__":
    main()
