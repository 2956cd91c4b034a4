"""Small simulated streams for the estimator tests (made once per session, seconds each)."""

import dataclasses
import shutil

import numpy as np
import yaml

from slamlens.eval import absolute_trajectory_error
from slamlens.io.run_output import read_run_output
from slamlens.io.initial_state import InitialState, read_initial_state, write_initial_state
from slamlens.io.stream import Stream
from slamlens.sim.euroc_replay import ReplayConfig, simulate_builtin_replay


def replay_stream(folder, seed=0, duration=3.0, noise=True, landmarks=60, exact_prior=False):
    """A built-in stereo replay (EuRoC calibration, 20 Hz). ``exact_prior``: the prior mean is the true state
    (the simulator's P2-style prior has a noisy velocity and zero biases, which a noise-free test must not have)."""
    config = ReplayConfig(pixel_sigma=1.0 if noise else 0.0, imu_noise=noise, target_per_frame=landmarks)
    simulate_builtin_replay(folder, seed=seed, duration=duration, config=config, progress=False)
    if exact_prior:
        stream = Stream.open(folder)
        truth, prior = stream.groundtruth_states, read_initial_state(folder / "initial_state.yaml")
        k = int(np.searchsorted(truth.t_ns, prior.t_ns))
        exact = InitialState(t_ns=prior.t_ns, p=truth.p[k], q_wxyz=truth.q_wxyz[k], v=truth.v[k], b_g=truth.b_g[k],
                             b_a=truth.b_a[k], sigma=prior.sigma)  # fmt: skip
        write_initial_state(folder / "initial_state.yaml", exact)
    return folder


def recount(folder):
    """Rewrite stream.yaml's record counts after a test edited the stream's files by hand (Stream.open compares
    them with the files)."""
    header = yaml.safe_load((folder / "stream.yaml").read_text())
    for key, name in (("frames", "frames.csv"), ("imu_samples", "imu.csv"), ("observations", "observations.csv")):
        lines = (folder / name).read_text().splitlines()
        header[key] = sum(1 for line in lines if line.strip() and not line.startswith("#"))
    (folder / "stream.yaml").write_text(yaml.safe_dump(header, sort_keys=False))
    return folder


def without_observations(source, folder, after_frame):
    """A copy of a stream whose frames after ``after_frame`` see no landmark (the front end lost everything)."""
    shutil.copytree(source, folder)
    lines = (folder / "observations.csv").read_text().splitlines(keepends=True)
    kept = [lines[0]] + [row for row in lines[1:] if int(row.split(",", 1)[0]) <= after_frame]
    (folder / "observations.csv").write_text("".join(kept))
    return recount(folder)


def replace_prior(folder, **changes):
    prior = read_initial_state(folder / "initial_state.yaml")
    write_initial_state(folder / "initial_state.yaml", dataclasses.replace(prior, **changes))


def decimated(source, folder, every):
    """A copy of a stream keeping every ``every``-th frame (renumbered), the IMU untouched: longer IMU intervals."""
    shutil.copytree(source, folder)
    frames = (folder / "frames.csv").read_text().splitlines(keepends=True)
    kept = {int(row.split(",", 1)[0]): i for i, row in enumerate(frames[1:: every])}
    (folder / "frames.csv").write_text(frames[0] + "".join(f"{new},{frames[1 + old].split(',', 1)[1]}"
                                                           for old, new in sorted(kept.items())))  # fmt: skip
    lines = (folder / "observations.csv").read_text().splitlines(keepends=True)
    rows = [row.split(",", 1) for row in lines[1:]]
    (folder / "observations.csv").write_text(lines[0] + "".join(f"{kept[int(f)]},{rest}" for f, rest in rows
                                                                if int(f) in kept))  # fmt: skip
    return recount(folder)


def run_ate(run_dir):
    """(ATE without alignment, run output) of a successful run folder; a failed run fails the test."""
    out = read_run_output(run_dir)
    assert out.info["status"] == "ok", out.info["message"]
    return absolute_trajectory_error(out.groundtruth.trajectory(), out.trajectory, "none"), out


def read_health(run_folder):
    """A run folder's health.csv as a numpy record array, one row per frame, fields named by its header."""
    return np.genfromtxt(run_folder / "health.csv", delimiter=",", names=True, dtype=None, encoding="utf-8",
                         comments=None, deletechars="")  # fmt: skip


def hover_stream(folder, hover=(3.0, 6.0), ramp=0.5, duration=8.0, seed=0, room=None):
    """A built-in stereo replay (noise-free) whose flight slows down to a hover over ``hover`` (seconds; speed and
    turn rate eased to zero over ``ramp`` s either side) and then flies on: the built-in figure-eight on a clock
    that stops."""
    from slamlens.io.states import NavStates
    from slamlens.sim.euroc_replay import builtin_trajectory, simulate_replay

    rate = 200.0
    t = np.arange(int(round(duration * rate)) + 1) / rate
    ease = np.clip(np.minimum(t - (hover[0] - ramp), (hover[1] + ramp) - t) / ramp, 0.0, 1.0)
    speed = 0.5 * (1.0 + np.cos(np.pi * ease))  # 1 in flight, 0 in the hover, C1 in between
    clock = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) / rate)])
    # Sampled at 2 kHz, the nearest rotation is within 0.25 ms of the clock (the replay fits a spline anyway).
    fine = builtin_trajectory(duration=clock[-1] + 0.01, rate=2000.0)
    s = (fine.t_ns - fine.t_ns[0]) * 1e-9
    p = np.column_stack([np.interp(clock, s, fine.p[:, i]) for i in range(3)])
    q = fine.q_wxyz[np.round(clock * 2000.0).astype(int)]
    truth = NavStates(t_ns=fine.t_ns[0] + np.round(t * 1e9).astype(np.int64), p=p, q_wxyz=q)
    config = ReplayConfig(pixel_sigma=0.0, imu_noise=False, target_per_frame=60, room=room)
    simulate_replay(folder, truth, seed=seed, config=config, progress=False)
    return folder
