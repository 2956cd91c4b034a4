"""Running a preset on a measurement stream: Python reads the stream and crosses into the C++ engine once per
frame; the outputs are the run folder of ``slamlens.io.run_output``."""

import copy
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from slamlens import _core, lie
from slamlens.estimators.health import HEALTH_COLUMNS, HealthMonitor, health_row
from slamlens.frontend.frame_stats import stream_notes
from slamlens.frontend.initialization import start_for_stream
from slamlens.estimators.presets import resolve
from slamlens.io.run_output import HEALTH_FILE, RunInfo
from slamlens.io.run_writer import RunFolderWriter
from slamlens.io.stream import Stream

EstimatorFailure = _core.estimators.EstimatorFailure

# EuRoC imu0/sensor.yaml: gyro and accel white noise, gyro and accel random walk.
EUROC_IMU_DENSITIES = (1.6968e-04, 2.0e-3, 1.9393e-05, 3.0e-3)


def engine_settings(settings, calibration):
    """``settings`` (a preset's, resolved) with a stream's calibration: the cameras, the IMU noise, gravity and the
    stream's pixel sigma. The engine decides from them what it uses (``Engine.settings``: stereo only with a right
    camera, pixel_sigma=0 replaced by the stream's)."""
    s = copy.copy(settings)
    s.cameras = [_core.estimators.CameraSetup(c.camera(), c.T_BC) for c in calibration.cameras]
    n = calibration.imu
    densities = [n.gyroscope_noise_density, n.accelerometer_noise_density, n.gyroscope_random_walk,
                 n.accelerometer_random_walk]  # fmt: skip
    # A noise-free stream declares zero noise; the estimator still needs finite weights, so it then assumes
    # EuRoC's ADIS16448 densities (imu0/sensor.yaml).
    s.set_imu_noise(*[d if d > 0 else floor for d, floor in zip(densities, EUROC_IMU_DENSITIES)])
    s.gravity = np.asarray(calibration.gravity, dtype=float)
    s.stream_pixel_sigma = float(calibration.pixel_sigma)
    s.validate()
    return s


@dataclass
class RunResult:
    """What a run produced, besides its folder: per-frame arrays and the failure, if any."""

    frames: int = 0
    status: str = ""  # run.json's: ok, degraded, failed or interrupted
    message: str = ""  # run.json's: the failure, or why the run is degraded
    failure: str = ""
    interrupted: str = ""  # why the run was stopped (Ctrl-C, SIGTERM) before the end of its input
    per_frame_seconds: list = field(default_factory=list)
    start_source: str = ""
    reintegrations: int = 0  # IMU intervals re-preintegrated because their bias estimate moved


def _imu_rows(stream, frame):
    imu = frame.imu
    if len(imu.t_ns) == 0:
        return np.zeros((0, 7))
    return np.column_stack([stream.seconds(imu.t_ns), imu.omega, imu.accel])


def _observations(frame):
    ids = np.ascontiguousarray(frame.landmark_ids, dtype=np.int64)
    return ids, np.ascontiguousarray(frame.uv.reshape(ids.size, 2 * frame.uv.shape[1]), dtype=float)


def engine_for(stream, preset, overrides=()):
    """A C++ engine configured by ``preset`` (with ``key=value`` overrides) for an open stream (what run_stream
    builds, for callers that step the engine themselves)."""
    return _core.estimators.Engine(engine_settings(resolve(preset, overrides), stream.calibration))


def step_engine(engine, stream, frame):
    """One frame into the engine -- the one Python -> C++ crossing per frame: frame 0 initializes it (from the
    stream's prior, or a static segment of its IMU), every later frame is processed. Returns the FrameResult and,
    for frame 0, the start it used (else None)."""
    if frame.index == 0:
        start = start_for_stream(stream, frame.t)
        out = engine.initialize(frame.t, start.R, start.v, start.p, start.bias, start.covariance,
                                _imu_rows(stream, frame), *_observations(frame))  # fmt: skip
        return out, start
    return engine.process_frame(frame.t, _imu_rows(stream, frame), *_observations(frame)), None


def run_stream(stream_dir, out_dir, preset, overrides=(), progress=True, max_frames=None, seed=None, on_frame=None):
    """Run ``preset`` (with ``key=value`` overrides) on a stream folder and write the run folder ``out_dir``.

    ``on_frame(frame, out)``, if given, is called after each processed frame with the stream's Frame and the
    engine's FrameResult (the causal estimate: pose, covariance, back-end seconds), e.g. to stream the run to a
    viewer as it goes.

    An estimator failure is written as a failed run (status and message in run.json, the states up to the
    failure kept) and returned in ``RunResult.failure``; it is not raised. An interruption (KeyboardInterrupt)
    is written as an interrupted run, then raised again.
    """
    settings = resolve(preset, overrides)
    stream = Stream.open(stream_dir)
    engine = _core.estimators.Engine(engine_settings(settings, stream.calibration))
    seconds, cpu, backend = [], [], []
    finalize_cpu = finalize_iterations = None
    result = RunResult()
    frames = stream.frames()
    total = len(stream) if max_frames is None else min(len(stream), max_frames)
    bar = tqdm(total=total, desc=f"{preset}", unit="frame", disable=not progress, leave=False)
    # Every frame's state and covariance go to disk as they come (temporary files, put in place at the end),
    # so memory does not grow with the sequence.
    imu = stream.calibration.imu
    monitor = HealthMonitor(imu_noise_declared=imu.gyroscope_noise_density > 0 and imu.accelerometer_noise_density > 0)
    with RunFolderWriter(out_dir, preset, settings.chart) as writer:
        health = writer.open_file(HEALTH_FILE)
        health.write("#" + ",".join(HEALTH_COLUMNS) + "\n")
        try:
            for frame in frames:
                if max_frames is not None and frame.index >= max_frames:
                    break
                wall, process = time.perf_counter(), time.process_time()
                out, start = step_engine(engine, stream, frame)
                if start is not None:
                    result.start_source = start.source
                seconds.append(time.perf_counter() - wall)
                cpu.append(time.process_time() - process)
                backend.append(out.seconds)
                result.reintegrations += out.reintegrations
                health.write(health_row(monitor.add(frame.index, frame.t, out, frame.imu)))
                writer.append(frame.t_ns, np.concatenate([out.p, lie.rot_to_quat(out.R), out.v, out.bias]),
                              out.covariance)  # fmt: skip
                if on_frame is not None:
                    on_frame(frame, out)
                bar.update(1)
        except EstimatorFailure as exc:
            result.failure = str(exc)
        except KeyboardInterrupt as exc:
            # Ctrl-C or SIGTERM (slamlens.cli.main turns it into this): the frames so far are written, marked.
            result.interrupted = str(exc) or "interrupted (Ctrl-C)"
            interruption = exc
        finally:
            bar.close()
        if engine.settings.batch and not result.failure and not result.interrupted:
            # Full smoothing: the trajectory is the final (converged) estimate of every state, not the causal
            # one; the covariances stay the per-frame marginals of the newest state (what an incremental
            # smoother reports).
            try:
                process = time.process_time()
                finalize_iterations = engine.finalize()
                finalize_cpu = time.process_time() - process
                result.reintegrations = engine.reintegrations
                smoothed = {frame: np.concatenate([p, lie.rot_to_quat(R), v, b])
                            for frame, _t, R, v, p, b in engine.window_states()}  # fmt: skip
                writer.replace_states([smoothed[k] for k in range(writer.frames)])
            except EstimatorFailure as exc:
                result.failure = str(exc)
        result.frames = writer.frames
        result.per_frame_seconds = seconds
        if result.interrupted:
            status, message = "interrupted", f"{result.interrupted} after {writer.frames} frames"
        else:
            status, message = monitor.status(result.failure), result.failure or monitor.message()
        result.status, result.message = status, message
        # What the engine ran with, read back from it (None: a setting that does not apply to this policy).
        used = engine.settings.to_dict()
        info = RunInfo(estimator=preset, settings={**used, "overrides": list(overrides)},
                       input=str(Path(stream_dir)), seed=seed, t0_ns=stream.t0_ns,
                       status=status, message=message, input_notes=stream_notes(stream.meta),
                       health=monitor.summary(result.failure))  # fmt: skip
        timing = {"frames": len(seconds), "total_seconds": float(np.sum(seconds)) if seconds else 0.0,
                  "per_frame_seconds": [float(s) for s in seconds],
                  # CPU time of the same (not inflated by other processes on a shared machine)
                  "per_frame_cpu_seconds": [float(s) for s in cpu],
                  # Inside the C++ engine only (per_frame_seconds adds the one Python -> C++ crossing per frame).
                  "backend_seconds": [float(s) for s in backend], "start": result.start_source}  # fmt: skip
        if finalize_cpu is not None:
            timing["finalize_cpu_seconds"] = finalize_cpu  # batch: the final solve after the last frame
            timing["finalize_iterations"] = finalize_iterations
        writer.finish(info, timing, stream.run_groundtruth)
    if result.interrupted:
        raise interruption
    return result
