"""``run_peer``: feed a measurement stream to one GTSAM back end, frame by frame, and write the run folder that
``slamlens run`` writes (``slamlens.io.run_output``).

Per frame: the adapter builds factors and values (timed as ``adapter_seconds``), the back end's ``update()``
runs (``update_seconds``), the newest state is read back (``estimate_seconds``) and, with
``settings.covariance``, its 15x15 joint marginal is queried and converted to slamlens' order and chart
(``covariance_seconds``) -- at every frame, or with ``covariance_every = k`` at frames 0, k, 2k, ... and the last
one (covariance.npz then holds those stamps only). The states written are the online ones: frame k's state as estimated right after
frame k's update (a filter's view, what NEES over time compares).

Any exception inside a frame (GTSAM's IndeterminantLinearSystemException arrives as RuntimeError) or a
non-finite estimate ends the run as an estimator failure: run.json gets ``status: failed`` and a message with
the frame index and the reason; the states of the frames before it are still written.
"""

import importlib.metadata
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slamlens import lie
from slamlens.frontend.frame_stats import stream_notes
from slamlens.io.run_output import CovarianceSeries, RunInfo, write_run_output
from slamlens.io.states import NavStates
from slamlens.io.stream import Stream
from slamlens.peers.covariance import CHART, covariance_to_slamlens
from slamlens.peers.factors import FrameFactors
from slamlens.peers.gtsam_import import require_gtsam
from slamlens.peers.prior import initial_prior
from slamlens.peers.settings import PEER_NAMES, PeerSettings
from slamlens.peers.smoothers import make_backend

CAMERA_FACTORS = {"projection": "GenericProjectionFactorCal3_S2 on undistorted pixels",
                  "smart": "SmartProjectionRigFactorPinholePoseCal3_S2 on undistorted pixels (one per landmark)"}
IMU_FACTOR = "CombinedImuFactor (PreintegratedCombinedMeasurements; midpoint readings, half-step attitude)"
TIMING_KEYS = ("adapter_seconds", "update_seconds", "estimate_seconds", "covariance_seconds")


@dataclass
class PeerResult:
    """What ``run_peer`` returns: ``status`` "ok" or "failed"; ``failed_frame`` is None on success."""

    estimator: str
    status: str
    message: str
    frames: int  # frames estimated (written)
    failed_frame: int | None
    out_dir: Path

    @property
    def ok(self):
        return self.status == "ok"


class EstimatorFailure(RuntimeError):
    def __init__(self, frame, t, reason):
        super().__init__(f"frame {frame} (t = {t:.3f} s): {reason}")
        self.frame = frame


class _Recorder:
    """Collects the per-frame states, covariances and timings."""

    def __init__(self):
        self.t_ns, self.rows = [], []
        self.covariance_t_ns, self.covariances = [], []  # the frames that have one (all, or every k-th)
        self.timing = {key: [] for key in TIMING_KEYS}  # wall seconds per frame
        self.cpu = dict.fromkeys(TIMING_KEYS, 0.0)  # this process's CPU seconds, summed over frames
        self.cpu_per_frame = []  # CPU seconds of adapter + update + estimate, per frame
        self.covariance_cpu_per_frame = []  # CPU seconds of the marginal query, per frame (0 without one)

    def add(self, t_ns, pose, velocity, bias, covariance, seconds):
        q = lie.rot_to_quat(pose.rotation().matrix())
        row = np.concatenate([pose.translation(), q, velocity, bias.gyroscope(), bias.accelerometer()])
        if not np.all(np.isfinite(row)):
            raise FloatingPointError("the estimate holds NaN or infinite values")
        if covariance is not None and not np.all(np.isfinite(covariance)):
            raise FloatingPointError("the marginal covariance holds NaN or infinite values")
        self.t_ns.append(t_ns)
        self.rows.append(row)
        if covariance is not None:
            self.covariance_t_ns.append(t_ns)
            self.covariances.append(covariance)
        for key, (wall, cpu) in zip(TIMING_KEYS, seconds):
            self.timing[key].append(wall)
            self.cpu[key] += cpu
        self.cpu_per_frame.append(sum(cpu for _, cpu in seconds[:3]))
        self.covariance_cpu_per_frame.append(seconds[3][1])

    def states(self):
        if not self.rows:
            return None
        rows = np.asarray(self.rows)
        return NavStates(t_ns=np.asarray(self.t_ns, dtype=np.int64), p=rows[:, 0:3], q_wxyz=rows[:, 3:7],
                           v=rows[:, 7:10], b_g=rows[:, 10:13], b_a=rows[:, 13:16])  # fmt: skip

    def covariance(self):
        if not self.covariances:
            return None
        return CovarianceSeries(np.asarray(self.covariance_t_ns, dtype=np.int64), np.asarray(self.covariances),
                                chart=CHART)  # fmt: skip

    def timing_dict(self, name):
        per_frame = [a + u + e for a, u, e in zip(*(self.timing[k] for k in TIMING_KEYS[:3]))]
        return {"backend": name, "frames": len(per_frame), "total_seconds": float(sum(per_frame)),
                "per_frame_seconds": per_frame, "per_frame_cpu_seconds": self.cpu_per_frame,
                "per_frame_covariance_cpu_seconds": self.covariance_cpu_per_frame,
                "note": "per_frame_seconds = adapter + update + estimate (covariance excluded); update_seconds is "
                        "GTSAM's update() alone; cpu_seconds: the same parts' CPU time in total (unlike the wall "
                        "times, not inflated by other processes on a shared machine), per_frame_cpu_seconds: "
                        "per frame; per_frame_covariance_cpu_seconds: the newest state's marginal, per frame",
                "cpu_seconds": dict(self.cpu), **self.timing}  # fmt: skip


def wants_covariance(settings, index, last):
    """Whether frame ``index`` (of frames 0..``last``) gets its marginal: every ``covariance_every``-th frame from
    frame 0, and the last frame, so a window ending at the stream's end ("last 10 s") ends at a sampled frame."""
    return settings.covariance and (index % settings.covariance_every == 0 or index == last)


class _Laps:
    """Wall and CPU seconds of consecutive pieces of a frame: ``lap()`` -> (wall, cpu) since the previous lap."""

    def __init__(self):
        self.wall, self.cpu = time.perf_counter(), time.process_time()

    def lap(self):
        wall, cpu = time.perf_counter(), time.process_time()
        out = (wall - self.wall, cpu - self.cpu)
        self.wall, self.cpu = wall, cpu
        return out


def _step(backend, factors, frame, recorder, want_covariance):
    laps = _Laps()
    graph, values, stamps, remove = factors.build(frame)
    t_adapter = laps.lap()
    backend.update(graph, values, stamps, remove)
    t_update = laps.lap()
    keys = factors.nav_keys(frame.index)
    pose, velocity, bias = backend.pose(keys[0]), backend.velocity(keys[1]), backend.bias(keys[2])
    factors.refresh_poses((pose, velocity, bias))
    t_estimate = laps.lap()
    covariance = None
    if want_covariance:
        covariance = covariance_to_slamlens(backend.joint_covariance(keys), pose.rotation().matrix())
    t_cov = laps.lap()
    recorder.add(frame.t_ns, pose, velocity, bias, covariance, (t_adapter, t_update, t_estimate, t_cov))


def run_peer(name, stream_dir, out_dir, settings=None):
    """Run GTSAM peer ``name`` (one of PEER_NAMES) on the stream in ``stream_dir``; write the run to ``out_dir``.

    ``settings``: dict of PeerSettings overrides (ValueError on unknown names). Returns a PeerResult; an
    estimator failure is reported there and in run.json, never raised. Bad input (no stream, no prior) raises
    InputFileError / ValueError before anything runs; a missing gtsam raises PeerUnavailableError.
    """
    if name not in PEER_NAMES:
        raise ValueError(f"unknown GTSAM peer '{name}'; expected one of {', '.join(PEER_NAMES)}")
    peer_settings = PeerSettings.from_dict(settings).for_peer(name)
    if peer_settings.landmarks == "smart" and name == "gtsam-batch-fls":
        raise ValueError("gtsam-batch-fls cannot run smart factors (it does not report factor slots); use "
                         "landmarks: projection")  # fmt: skip
    gtsam = require_gtsam()
    stream = Stream.open(stream_dir)
    prior, prior_source = initial_prior(stream, peer_settings)
    backend = make_backend(gtsam, name, peer_settings)
    factors = FrameFactors(gtsam, stream.calibration, peer_settings, prior, backend)
    recorder = _Recorder()
    failure = None
    last = len(stream) - 1
    for frame in stream:
        try:
            _step(backend, factors, frame, recorder, wants_covariance(peer_settings, frame.index, last))
        except Exception as exc:  # noqa: BLE001 - any GTSAM/numeric error is this estimator's failure
            reason = " ".join(str(exc).split()) or type(exc).__name__
            failure = EstimatorFailure(frame.index, frame.t, f"{type(exc).__name__}: {reason}")
            break
    recorded = {**peer_settings.to_dict(), "lag_s": None if name == "gtsam-isam2" else peer_settings.lag_s}
    info = RunInfo(
        estimator=name,
        settings={**recorded, "prior_source": prior_source, "gtsam_version": importlib.metadata.version("gtsam"),
                  "camera_factors": CAMERA_FACTORS[peer_settings.landmarks],
                  "imu_factor": IMU_FACTOR,
                  "landmarks_inserted": factors.landmarks.num_landmarks,
                  "camera_factors_added": factors.landmarks.num_factors},  # fmt: skip
        input=str(Path(stream_dir).resolve()),
        input_notes=stream_notes(stream.meta),
        seed=stream.meta.get("seed"),
        t0_ns=stream.t0_ns,
        status="failed" if failure else "ok",
        message=str(failure) if failure else "",
    )
    states = recorder.states()
    write_run_output(out_dir, info, states=states, covariance=recorder.covariance(),
                     timing=recorder.timing_dict(name), groundtruth=stream.run_groundtruth)  # fmt: skip
    return PeerResult(estimator=name, status=info.status, message=info.message, frames=len(recorder.rows),
                      failed_frame=failure.frame if failure else None, out_dir=Path(out_dir))  # fmt: skip


def run_peer_spec(spec, run_dir):
    """``run_peer`` for the experiment runner's ``run_fn(spec, run_dir)`` (a spec with ``estimator``, ``input``,
    ``settings``); returns a JSON-ready summary for its ``done`` marker."""
    result = run_peer(spec.estimator, spec.input, run_dir, spec.settings)
    return {"status": result.status, "message": result.message, "frames": result.frames,
            "failed_frame": result.failed_frame}  # fmt: skip
