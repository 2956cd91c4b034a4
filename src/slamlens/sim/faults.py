"""Fault injection: a copy of a measurement stream with one of the faults real sensors and front ends produce.

Each fault is a function of the stream's arrays (:class:`StreamData`, all in memory: meant for the short streams
of tests and of ``benchmarks/fault_table.py``) that returns the edited arrays; :func:`inject` reads a stream,
applies one, and writes the result as a new stream (counts in stream.yaml consistent with its files, ground
truth, calibration, prior and true landmarks copied). ``FAULTS`` names the faults the fault table runs, with
their parameters.

Times are seconds since the stream start. The ground truth stays the truth: a fault changes what the sensors
report, not how the body moved (a time jump shifts the clock of every measurement after it, and the truth with
it, since the truth is sampled on the same clock).
"""

import shutil
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from slamlens.io.imu import ImuSamples
from slamlens.io.states import NavStates
from slamlens.io.stream import Stream, StreamWriter

COPIED_FILES = ("initial_state.yaml", "landmarks.csv")


@dataclass
class StreamData:
    """A stream's measurements in memory: IMU rows, frame times and per-frame observations (int64 ns)."""

    t0_ns: int
    imu: ImuSamples
    frame_t_ns: np.ndarray  # (F,)
    observations: list  # per frame: (ids (N,), uv_left (N, 2), uv_right (N, 2))
    width: float  # image size of camera 0 (outliers are drawn inside it)
    height: float
    clock_jump: tuple = ()  # (from t_ns, shift ns) of a time jump: the truth is restamped with the measurements

    def seconds(self, t_ns):
        return (np.asarray(t_ns, dtype=np.int64) - self.t0_ns) * 1e-9

    def frames_between(self, start_s, end_s):
        t = self.seconds(self.frame_t_ns)
        return np.flatnonzero((t >= start_s) & (t < end_s))

    def imu_between(self, start_s, end_s):
        t = self.seconds(self.imu.t_ns)
        return (t >= start_s) & (t < end_s)


def read_stream_data(path):
    stream = Stream.open(path)
    camera = stream.calibration.cameras[0]
    # Left and right pixels per frame (a mono stream's right ones all NaN), as the fault injectors edit them.
    observations = [(f.landmark_ids.copy(), f.uv[:, 0].copy(),
                     f.uv[:, 1].copy() if f.uv.shape[1] > 1 else np.full((len(f), 2), np.nan)) for f in stream]
    imu = ImuSamples(stream.imu.t_ns.copy(), stream.imu.omega.copy(), stream.imu.accel.copy())
    return StreamData(stream.t0_ns, imu, stream.frame_times_ns.copy(), observations, float(camera.width),
                      float(camera.height))  # fmt: skip


def _with_imu(data, keep=None, omega=None, accel=None, t_ns=None):
    imu = data.imu
    keep = np.ones(imu.t_ns.size, bool) if keep is None else keep
    t_ns = imu.t_ns if t_ns is None else t_ns
    omega = imu.omega if omega is None else omega
    accel = imu.accel if accel is None else accel
    return replace(data, imu=ImuSamples(t_ns[keep], omega[keep], accel[keep]))


# -- the faults ---------------------------------------------------------------------------------------------
def _wrong_matches(data, rng, ids, left, right, bad):
    """One frame's observations with those marked ``bad`` moved to a uniformly random pixel (a stereo one keeps the
    right pixel on the left one's row, as a bad match would); copies, the inputs are left as they are."""
    left, right = left.copy(), right.copy()
    left[bad] = rng.uniform([0, 0], [data.width, data.height], (int(bad.sum()), 2))
    stereo = bad & np.isfinite(right[:, 0])
    right[stereo, 0] = rng.uniform(0, data.width, int(stereo.sum()))
    right[stereo, 1] = left[stereo, 1]
    return ids, left, right


def outliers(data, rate=0.1, start_s=0.0, end_s=np.inf, seed=0):
    """A fraction ``rate`` of the observations of frames in [start_s, end_s) moved to a uniformly random pixel
    (both cameras; a stereo outlier keeps the right pixel on the left one's row, as a bad match would)."""
    rng = np.random.default_rng(seed)
    observations = list(data.observations)
    for k in data.frames_between(start_s, end_s):
        ids, left, right = observations[k]
        observations[k] = _wrong_matches(data, rng, ids, left, right, rng.random(ids.size) < rate)
    return replace(data, observations=observations)


def wrong_first_matches(data, rate=0.1, seed=0):
    """A fraction ``rate`` of the tracks start with a wrong match: their first observation moved to a random pixel
    (a stereo one on the left pixel's row, so the single stereo view is self-consistent), the rest left right."""
    rng = np.random.default_rng(seed)
    seen, observations = set(), []
    for ids, left, right in data.observations:
        new = np.array([i not in seen for i in ids.tolist()], dtype=bool)
        seen.update(ids.tolist())
        observations.append(_wrong_matches(data, rng, ids, left, right, new & (rng.random(ids.size) < rate)))
    return replace(data, observations=observations)


def imu_gap(data, start_s, length_s):
    """No IMU samples in [start_s, start_s + length_s) (a dropped USB buffer, a driver restart)."""
    return _with_imu(data, keep=~data.imu_between(start_s, start_s + length_s))


def imu_ends_early(data, before_end_s):
    """The IMU stops ``before_end_s`` seconds before the last frame."""
    end = data.seconds(data.frame_t_ns[-1]) - before_end_s
    return _with_imu(data, keep=data.seconds(data.imu.t_ns) < end)


def imu_at_rate(data, rate_hz):
    """The IMU decimated to ``rate_hz`` (e.g. the camera rate)."""
    t = data.seconds(data.imu.t_ns)
    bins = np.floor(t * rate_hz + 1e-9).astype(np.int64)
    keep = np.concatenate(([True], np.diff(bins) > 0))
    return _with_imu(data, keep=keep)


def drop_frames(data, start_s, length_s):
    """The frames of [start_s, start_s + length_s) never arrive (the IMU goes on)."""
    drop = set(data.frames_between(start_s, start_s + length_s).tolist())
    keep = [k for k in range(data.frame_t_ns.size) if k not in drop]
    return replace(data, frame_t_ns=data.frame_t_ns[keep], observations=[data.observations[k] for k in keep])


def time_jump(data, at_s, jump_s):
    """Every measurement from ``at_s`` on is stamped ``jump_s`` later (a clock that jumps forward): the IMU shows
    a gap of ``jump_s`` in which the body, per its last sample, went on turning and accelerating."""
    shift = np.int64(round(jump_s * 1e9))
    imu_t = data.imu.t_ns + np.where(data.seconds(data.imu.t_ns) >= at_s, shift, 0)
    frame_t = data.frame_t_ns + np.where(data.seconds(data.frame_t_ns) >= at_s, shift, 0)
    at_ns = data.t0_ns + np.int64(round(at_s * 1e9))
    return replace(_with_imu(data, t_ns=imu_t), frame_t_ns=frame_t, clock_jump=(at_ns, shift))


def textureless(data, start_s, length_s):
    """Frames of [start_s, start_s + length_s) see nothing (a white wall, darkness)."""
    observations = list(data.observations)
    for k in data.frames_between(start_s, start_s + length_s):
        observations[k] = (np.empty(0, np.int64), np.empty((0, 2)), np.empty((0, 2)))
    return replace(data, observations=observations)


def bias_step(data, at_s, gyro=(0.0, 0.0, 0.0), accel=(0.0, 0.0, 0.0)):
    """A constant added to the gyro (rad/s) and accelerometer (m/s^2) readings from ``at_s`` on."""
    after = data.seconds(data.imu.t_ns) >= at_s
    omega, acc = data.imu.omega.copy(), data.imu.accel.copy()
    omega[after] += np.asarray(gyro, float)
    acc[after] += np.asarray(accel, float)
    return _with_imu(data, omega=omega, accel=acc)


def clipping(data, start_s, length_s, gyro_max, accel_max):
    """Readings saturated at +-gyro_max (rad/s) and +-accel_max (m/s^2) during [start_s, start_s + length_s)."""
    during = data.imu_between(start_s, start_s + length_s)
    omega, acc = data.imu.omega.copy(), data.imu.accel.copy()
    omega[during] = np.clip(omega[during], -gyro_max, gyro_max)
    acc[during] = np.clip(acc[during], -accel_max, accel_max)
    return _with_imu(data, omega=omega, accel=acc)


def swapped_axes(data, sensor="accel", axes=(0, 2)):
    """Two axes of one sensor swapped (a wrong column order in the IMU log)."""
    values = (data.imu.accel if sensor == "accel" else data.imu.omega).copy()
    values[:, list(axes)] = values[:, list(axes[::-1])]
    return _with_imu(data, **{("accel" if sensor == "accel" else "omega"): values})


def gyro_in_degrees(data):
    """The gyro logged in deg/s where rad/s is expected."""
    return _with_imu(data, omega=np.degrees(data.imu.omega))


# name -> (function, keyword arguments): what benchmarks/fault_table.py and tests/test_faults.py run, on streams
# of a few seconds (the times assume at least 5 s).
FAULTS = {
    "outliers 2 %": (outliers, {"rate": 0.02}),
    "outliers 10 %": (outliers, {"rate": 0.10}),
    "outlier burst 50 % for 0.5 s": (outliers, {"rate": 0.5, "start_s": 3.0, "end_s": 3.5}),
    "IMU gap 0.5 s": (imu_gap, {"start_s": 3.0, "length_s": 0.5}),
    "IMU ends 1 s early": (imu_ends_early, {"before_end_s": 1.0}),
    "IMU at camera rate": (imu_at_rate, {"rate_hz": 20.0}),
    "dropped frames 1 s": (drop_frames, {"start_s": 3.0, "length_s": 1.0}),
    "time jump 0.5 s": (time_jump, {"at_s": 3.0, "jump_s": 0.5}),
    "textureless 1 s": (textureless, {"start_s": 3.0, "length_s": 1.0}),
    "gyro+accel bias step": (bias_step, {"at_s": 3.0, "gyro": (0.05, 0.05, 0.0), "accel": (0.5, 0.5, 0.0)}),
    "accel bias jump 0.3": (bias_step, {"at_s": 3.0, "accel": (0.3, 0.0, 0.0)}),
    "IMU clipping 2 s": (clipping, {"start_s": 3.0, "length_s": 2.0, "gyro_max": 0.3, "accel_max": 4.0}),
    "swapped accel x/z": (swapped_axes, {"sensor": "accel", "axes": (0, 2)}),
    "gyro in deg/s": (gyro_in_degrees, {}),
}


def write_stream_data(source, out, data, note):
    """Write ``data`` as a stream ``out`` with the calibration, prior, landmarks and ground truth of ``source``."""
    source, out = Path(source), Path(out)
    stream = Stream.open(source)
    meta = {**stream.meta, "fault": note}
    with StreamWriter(out, stream.calibration, source=f"{stream.source} + fault: {note}", meta=meta) as w:
        w.add_imu(data.imu.t_ns, data.imu.omega, data.imu.accel)
        for t_ns, (ids, left, right) in zip(data.frame_t_ns, data.observations):
            w.add_frame(t_ns, ids, left, right if len(stream.calibration.cameras) > 1 else None)
        truth = stream.groundtruth_states
        if truth is not None and data.clock_jump:
            at_ns, shift = data.clock_jump
            truth = NavStates(truth.t_ns + np.where(truth.t_ns >= at_ns, shift, 0), truth.p, truth.q_wxyz, truth.v,
                              truth.b_g, truth.b_a)  # fmt: skip
        if truth is not None:
            w.set_groundtruth(truth)
        for name in COPIED_FILES:
            if (source / name).is_file():
                shutil.copyfile(source / name, out / name)
    return out


def inject(source, out, fault, **kwargs):
    """Write a copy of stream ``source`` as ``out`` with ``fault`` (a name of FAULTS, or one of the functions
    above with its keyword arguments) applied; returns ``out``."""
    if isinstance(fault, str):
        function, defaults = FAULTS[fault]
        kwargs, note = {**defaults, **kwargs}, fault
    else:
        function, note = fault, fault.__name__
    data = function(read_stream_data(source), **kwargs)
    return write_stream_data(source, out, data, note)
