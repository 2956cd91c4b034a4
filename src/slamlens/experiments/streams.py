"""The simulated measurement streams of the experiments, made through the experiment runner so they are made in
parallel, cached under ``OUT/streams`` (keyed by simulator, configuration and seed) and made again only when
missing or unfinished.

A stream spec is a RunSpec whose ``estimator`` names the simulator ("torus", "euroc-replay", "euroc-render") or
"left-camera" (the mono copy of another stream), whose ``input`` is the ground-truth file (replay), "torus" or
the stream copied, and whose ``settings`` hold the configuration.
"""

from dataclasses import asdict
from pathlib import Path

from slamlens.experiments.run_spec import RunSpec
from slamlens.experiments.sequences import flight_window, rest_before_takeoff

STREAM_KINDS = ("torus", "euroc-replay", "euroc-render", "left-camera")
REST_LEAD_S = 2.5  # seconds of the stand-still before take-off a rendered flight starts with


def torus_spec(seed, **config):
    """P2's torus scene with TorusConfig fields ``config`` (e.g. duration, target_per_frame)."""
    return RunSpec("torus", "torus", seed, {"config": dict(config)})


def replay_spec(groundtruth_file, seed, imu_file=None, **config):
    """A replay of a EuRoC ground truth with ReplayConfig fields ``config``; ``imu_file`` for the real IMU."""
    settings = {"config": dict(config), "imu_file": None if imu_file is None else str(imu_file)}
    return RunSpec("euroc-replay", str(groundtruth_file), seed, settings)


def render_spec(groundtruth_file, seed, tracker, **config):
    """A rendered EuRoC folder of a ground truth (ReplayConfig fields ``config``) run through the ``tracker``
    front end (its default settings): the stream is the front end's. The renderer's version, the front end's
    version and its settings are part of the key, so a changed default is not mistaken for a cached stream."""
    from slamlens.frontend.settings import FRONTEND_VERSION, FrontendSettings
    from slamlens.sim.image_replay import RENDER_VERSION

    settings = {"config": dict(config), "tracker": tracker, "renderer_version": RENDER_VERSION,
                "frontend": {"version": FRONTEND_VERSION, "settings": asdict(FrontendSettings())}}  # fmt: skip
    return RunSpec("euroc-render", str(groundtruth_file), seed, settings)


def rendered_flight_spec(sequence, seed, tracker, flight_s=None):
    """The rendered flight of a sequence (experiments.sequences.Sequence) that every ``--vision images`` table runs
    on, so tables reproduced into one folder share it: from the last REST_LEAD_S of the stand-still before
    take-off (static initialization takes its first second) to the end of the sequence, or to ``flight_s``
    seconds after take-off."""
    takeoff = flight_window(sequence.groundtruth)[0]
    start = max(rest_before_takeoff(sequence.groundtruth), takeoff - REST_LEAD_S)
    config = {"start": start}
    if flight_s is not None:
        config["duration"] = takeoff - start + float(flight_s)
    return render_spec(sequence.groundtruth, seed, tracker, **config)


def left_camera_spec(stream_dir, seed, end_ns=None):
    """The mono copy of the stereo stream ``stream_dir`` (slamlens.io.left_camera), ending at ``end_ns``."""
    return RunSpec("left-camera", str(stream_dir), seed, {"end_ns": None if end_ns is None else int(end_ns)})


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
    if spec.estimator == "euroc-render":
        return _rendered_stream(spec, Path(run_dir))
    if spec.estimator == "left-camera":
        from slamlens.io.left_camera import write_left_camera_copy

        return write_left_camera_copy(spec.input, Path(run_dir), spec.settings["end_ns"])
    raise ValueError(f"unknown stream kind '{spec.estimator}': expected one of {', '.join(STREAM_KINDS)}")


def _rendered_stream(spec, run_dir):
    """Render the images beside ``run_dir``, run the front end into it, then delete the images (disk: a flight
    is ~1.2 GB of PNGs; the stream is a few MB). Returns the render summary and the front end's."""
    import shutil

    from slamlens.frontend import run_frontend
    from slamlens.sim.euroc_replay import ReplayConfig
    from slamlens.sim.image_replay import RenderConfig, render_euroc_replay_file

    images = run_dir.parent / f".{run_dir.name}-images"
    shutil.rmtree(images, ignore_errors=True)
    try:
        config = RenderConfig(replay=ReplayConfig(**spec.settings["config"]))
        rendered = render_euroc_replay_file(images, spec.input, seed=spec.seed, config=config, progress=False)
        fe = run_frontend(images, run_dir, tracker=spec.settings["tracker"],
                          meta={"rendered_from": spec.input, "render": rendered})  # fmt: skip
    finally:
        shutil.rmtree(images, ignore_errors=True)
    return {"frames": len(fe.stats), "skipped": len(fe.skipped), **{k: v for k, v in fe.summary.items()
                                                                     if isinstance(v, (int, float))}}
