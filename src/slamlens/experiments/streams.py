"""The simulated measurement streams of the experiments, made through the experiment runner so they are made in
parallel, cached under ``OUT/streams`` (keyed by simulator, configuration and seed) and made again only when
missing or unfinished.

A stream spec is a RunSpec whose ``estimator`` names the simulator ("torus" or "euroc-replay"), whose ``input``
is the ground-truth file (replay) or "torus", and whose ``settings`` hold the simulator's configuration.
"""

from pathlib import Path

from slamlens.experiments.run_spec import RunSpec

STREAM_KINDS = ("torus", "euroc-replay")


def torus_spec(seed, **config):
    """P2's torus scene with TorusConfig fields ``config`` (e.g. duration, target_per_frame)."""
    return RunSpec("torus", "torus", seed, {"config": dict(config)})


def replay_spec(groundtruth_file, seed, imu_file=None, **config):
    """A replay of a EuRoC ground truth with ReplayConfig fields ``config``; ``imu_file`` for the real IMU."""
    settings = {"config": dict(config), "imu_file": None if imu_file is None else str(imu_file)}
    return RunSpec("euroc-replay", str(groundtruth_file), seed, settings)


def make_stream(spec, run_dir):
    """``run_fn`` of a stream spec: simulate the stream into ``run_dir``; returns the simulator's counts."""
    if spec.estimator == "torus":
        from slamlens.sim.torus import TorusConfig, simulate_torus

        config = TorusConfig(**spec.settings["config"])
        return simulate_torus(Path(run_dir), seed=spec.seed, config=config, progress=False)
    if spec.estimator == "euroc-replay":
        from slamlens.sim.euroc_replay import ReplayConfig, simulate_euroc_replay

        config = ReplayConfig(**spec.settings["config"])
        return simulate_euroc_replay(Path(run_dir), spec.input, seed=spec.seed, config=config,
                                     imu_file=spec.settings.get("imu_file"), progress=False)  # fmt: skip
    raise ValueError(f"unknown stream kind '{spec.estimator}': expected one of {', '.join(STREAM_KINDS)}")
