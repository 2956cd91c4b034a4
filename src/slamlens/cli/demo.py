"""``slamlens demo``: the README's main job, on built-in simulated data (no data files needed).

It simulates a shortened P2 torus scene (mono, 10 Hz) and a built-in stereo replay with EuRoC's calibration
(20 Hz), runs several presets of the one engine on both, and writes a table (Markdown + CSV) of ATE, NEES and
back-end time per frame, with trajectory and NEES plots (PNG), into the output folder.
"""

from pathlib import Path

import numpy as np

DEMO_PRESETS = ("msckf", "okvis", "swf", "fls", "ri-fls")


def register(subparsers):
    p = subparsers.add_parser("demo", help="simulate two scenes, run several presets, print and plot the results")
    p.add_argument("--out", default="demo_output", help="output folder (default: demo_output)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--torus-seconds", type=float, default=30.0)
    p.add_argument("--replay-seconds", type=float, default=10.0)
    p.add_argument("--presets", nargs="+", default=list(DEMO_PRESETS), metavar="PRESET")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=run)


def _simulate(out, args):
    from slamlens.sim.euroc_replay import ReplayConfig, simulate_builtin_replay
    from slamlens.sim.torus import simulate_torus

    scenes = {"torus": out / "streams" / "torus", "replay": out / "streams" / "replay"}
    simulate_torus(scenes["torus"], seed=args.seed, duration=args.torus_seconds, progress=False)
    # 60 landmarks per frame keeps the demo under two minutes for the window smoothers.
    simulate_builtin_replay(scenes["replay"], seed=args.seed, duration=args.replay_seconds,
                            config=ReplayConfig(target_per_frame=60), progress=False)  # fmt: skip
    return scenes


def _row(scene, preset, run_dir, result):
    from slamlens.eval import absolute_trajectory_error
    from slamlens.eval.monte_carlo import monte_carlo_from_dirs
    from slamlens.io.run_output import read_run_output

    row = {"scene": scene, "estimator": preset, "status": result.status}
    out = read_run_output(run_dir)
    if result.failure:
        row["message"] = result.failure
        return row, out
    ate = absolute_trajectory_error(out.groundtruth.trajectory(), out.trajectory, "posyaw")
    summary = monte_carlo_from_dirs([run_dir]).summary(last_seconds=5.0)
    row.update(ate_m=ate.translation_rmse_m, rotation_deg=ate.rotation_rmse_deg,
               nees_position=summary["nees_position"], nees_orientation=summary["nees_orientation"],
               nees_pose=summary["nees_pose"],
               ms_per_frame=1000 * float(np.median(result.per_frame_seconds)))  # fmt: skip
    return row, out


def _plot(out_dir, scene, outputs):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from slamlens.io.atomic import atomic_write

    fig, ax = plt.subplots(figsize=(6, 5))
    truth = next(iter(outputs.values())).groundtruth
    ax.plot(truth.p[:, 0], truth.p[:, 1], "k-", lw=2, label="ground truth")
    for preset, out in outputs.items():
        ax.plot(out.trajectory.p[:, 0], out.trajectory.p[:, 1], lw=1, label=preset)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{scene}: trajectories (top view)")
    ax.axis("equal")
    ax.legend(fontsize=8)
    fig.tight_layout()
    with atomic_write(out_dir / f"{scene}_trajectories.png", "wb") as f:
        fig.savefig(f, format="png", dpi=110)
    plt.close(fig)


def _nees_plot(out_dir, scene, run_dirs):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from slamlens.eval.monte_carlo import monte_carlo_from_dirs
    from slamlens.io.atomic import atomic_write

    fig, ax = plt.subplots(figsize=(7, 4))
    for preset, run_dir in run_dirs.items():
        mc = monte_carlo_from_dirs([run_dir])
        ax.semilogy(mc.t, mc.nees["pose"], lw=1, label=preset)
    ax.axhline(6.0, color="k", ls="--", lw=1, label="expected (6)")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("pose NEES (1 run)")
    ax.set_title(f"{scene}: pose NEES")
    ax.legend(fontsize=8)
    fig.tight_layout()
    with atomic_write(out_dir / f"{scene}_nees.png", "wb") as f:
        fig.savefig(f, format="png", dpi=110)
    plt.close(fig)


def run(args):
    from tqdm import tqdm

    from slamlens.estimators.runner import run_stream
    from slamlens.experiments.tables import Table, provenance, write_table

    out = Path(args.out)
    print(f"slamlens demo: simulating a {args.torus_seconds:.0f} s torus (P2, mono) and a "
          f"{args.replay_seconds:.0f} s stereo replay (EuRoC calibration) ...")  # fmt: skip
    scenes = _simulate(out, args)
    rows = []
    jobs = [(scene, preset) for scene in scenes for preset in args.presets]
    outputs = {scene: {} for scene in scenes}
    run_dirs = {scene: {} for scene in scenes}
    for scene, preset in tqdm(jobs, desc="runs", unit="run", disable=args.no_progress):
        run_dir = out / "runs" / scene / preset
        result = run_stream(scenes[scene], run_dir, preset, progress=False, seed=args.seed)
        row, run_out = _row(scene, preset, run_dir, result)
        rows.append(row)
        if row["status"] in ("ok", "degraded"):
            outputs[scene][preset] = run_out
            run_dirs[scene][preset] = run_dir
    columns = ["scene", "estimator", "status", "ate_m", "rotation_deg", "nees_position", "nees_orientation",
               "nees_pose", "ms_per_frame"]  # fmt: skip
    table = Table(header=columns, rows=[[row.get(c, "") for c in columns] for row in rows], notes=[])
    write_table(out, "demo", "slamlens demo: presets of one engine on two simulated scenes", table,
                made_by=provenance([args.seed]))  # fmt: skip
    for scene in scenes:
        if outputs[scene]:
            _plot(out, scene, outputs[scene])
            _nees_plot(out, scene, run_dirs[scene])
    print(f"\n{'scene':<7} {'estimator':<9} {'ATE [m]':>8} {'rot [deg]':>9} {'NEES pos':>9} {'NEES rot':>9} "
          f"{'NEES pose':>9} {'ms/frame':>9}")  # fmt: skip
    for row in rows:
        if row["status"] not in ("ok", "degraded"):
            print(f"{row['scene']:<7} {row['estimator']:<9} FAILED: {row['message']}")
            continue
        print(f"{row['scene']:<7} {row['estimator']:<9} {row['ate_m']:>8.4f} {row['rotation_deg']:>9.3f} "
              f"{row['nees_position']:>9.2f} {row['nees_orientation']:>9.2f} {row['nees_pose']:>9.2f} "
              f"{row['ms_per_frame']:>9.2f}{'  (degraded: see its run.json)' if row['status'] == 'degraded' else ''}")
    print("\nATE after 4-DOF (position + yaw) alignment; NEES of one run averaged over its last 5 s (expected 3, 3, 6);")
    print(f"table and plots in {out}/ (demo.md, demo.csv, *_trajectories.png, *_nees.png)")
    return 1 if any(row["status"] not in ("ok", "degraded") for row in rows) else 0
