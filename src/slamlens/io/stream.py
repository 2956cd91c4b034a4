"""The measurement stream on disk (DESIGN.md Sec. 4): one directory read by every estimator and peer.

Files (times are int64 nanoseconds; CSV headers start with ``#``; the README section "Measurement stream
format" is the reference):

- ``stream.yaml``       format/version, ``t0_ns`` (the stream start), counts, source, free-form ``meta``;
                        written last, so its presence marks a complete stream.
- ``calibration.yaml``  cameras, IMU noise, gravity, pixel sigma (:mod:`slamlens.io.stream_calibration`).
- ``imu.csv``           ``#t_ns,wx,wy,wz,ax,ay,az``.
- ``frames.csv``        ``#frame,t_ns``, frames numbered 0, 1, 2, ... (a frame may have no observations).
- ``observations.csv``  ``#frame,landmark,u0,v0,u1,v1``, sorted by frame; ``u1,v1`` are ``nan`` when the
                        landmark is not seen (or there is no) right camera.
- optional ``groundtruth.txt`` (TUM, T_WB), ``groundtruth_states.csv`` (ASL order t,p,q_wxyz,v,b_g,b_a), or
  ``groundtruth_positions.csv`` (``#t_ns,px,py,pz``: a positions-only ground truth, as EuRoC's Leica),
  ``initial_state.yaml`` (the prior an estimator starts from), ``landmarks.csv`` (``#landmark,x,y,z``, true
  world points of simulations).

Reading is frame by frame: IMU and frame times are loaded (small), observations are parsed block by block as
the frames are iterated, so a 30-minute sequence never sits in memory as a whole.
"""

import contextlib
import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from slamlens.io.atomic import atomic_write
from slamlens.io.calibration import read_yaml, yaml_field
from slamlens.io.csv_table import BLOCK_ROWS, TableSpec, append_rows, columns, iter_table, read_table, write_table
from slamlens.io.errors import InputFileError
from slamlens.io.imu import ImuSamples, read_imu_csv, write_imu_rows
from slamlens.io.initial_state import read_initial_state, write_initial_state
from slamlens.io.landmarks import read_landmarks_csv, write_landmarks_csv
from slamlens.io.states import (read_position_csv, read_states_csv, states_from_trajectory, write_groundtruth_tum,
                                write_position_csv, write_states_csv)  # fmt: skip
from slamlens.io.stream_calibration import read_stream_calibration, write_stream_calibration
from slamlens.io.tum import read_tum

FORMAT_NAME = "slamlens-stream"
FORMAT_VERSION = 1
FRAME_SPEC = TableSpec(tuple(columns("frame:int,t_ns:int")), order=(("frame", "strict"), ("t_ns", "strict")))
OBS_SPEC = TableSpec(tuple(columns("frame:int,landmark:int,u0,v0,u1:float_or_nan,v1:float_or_nan")),
                     order=(("frame", "nondecreasing"),))  # fmt: skip
OBS_FORMATS = ["%d", "%d", "%.6f", "%.6f", "%.6f", "%.6f"]
POSITIONS_FILE = "groundtruth_positions.csv"


@dataclass
class Frame:
    """One camera frame: observations and the IMU samples since the previous frame.

    ``landmark_ids`` (N,) int64; ``uv_left``, ``uv_right`` (N, 2) pixels (``uv_right`` NaN rows where the right
    camera does not see the landmark; all NaN for mono). ``imu``: samples with previous frame time < t <= this
    frame's time (for frame 0: all samples up to it). ``t`` is seconds since the stream start ``t0_ns``.
    """

    index: int
    t_ns: int
    t: float
    landmark_ids: np.ndarray
    uv_left: np.ndarray
    uv_right: np.ndarray
    imu: ImuSamples

    def __len__(self):
        return self.landmark_ids.size

    @property
    def stereo_mask(self):
        """Observations that have a right-camera pixel."""
        return np.isfinite(self.uv_right[:, 0])


class Stream:
    """A measurement stream directory opened for reading. Use ``Stream.open(path)``."""

    def __init__(self, path, header, calibration, imu, frame_times_ns):
        self.path = Path(path)
        self.header = header
        self.calibration = calibration
        self.imu = imu
        self.frame_times_ns = frame_times_ns
        self.t0_ns = int(header["t0_ns"])

    @classmethod
    def open(cls, path):
        """Open and validate the small files (header, calibration, IMU, frame times); observations are lazy."""
        path = Path(path)
        header_path = path / "stream.yaml"
        if not header_path.is_file():
            raise InputFileError(path, "not a slamlens stream (no stream.yaml; incomplete or not written yet)")
        header = read_yaml(header_path)
        if yaml_field(header, "format", header_path) != FORMAT_NAME:
            raise InputFileError(header_path, f"field 'format' must be '{FORMAT_NAME}'")
        version = yaml_field(header, "version", header_path)
        if version != FORMAT_VERSION:
            raise InputFileError(header_path, f"format version {version!r} is not supported (expected 1)")
        t0 = yaml_field(header, "t0_ns", header_path)
        if not isinstance(t0, int):
            raise InputFileError(header_path, f"field 't0_ns' must be an integer, got {t0!r}")
        calibration = read_stream_calibration(path / "calibration.yaml")
        imu = read_imu_csv(path / "imu.csv")
        frames = read_table(path / "frames.csv", FRAME_SPEC)
        expected = np.arange(frames["frame"].size)
        if not np.array_equal(frames["frame"], expected):
            k = int(np.argmax(frames["frame"] != expected))
            raise InputFileError(path / "frames.csv", f"frame {frames['frame'][k]} out of sequence, expected {k}",
                                 line=int(frames["_line"][k]))  # fmt: skip
        _check_counts(header_path, header, {"frames": frames["t_ns"].size, "imu_samples": imu.t_ns.size,
                                            "observations": _data_rows(path / "observations.csv")})  # fmt: skip
        return cls(path, header, calibration, imu, frames["t_ns"])

    # -- small facts ------------------------------------------------------------------------------------------
    def __len__(self):
        return self.frame_times_ns.size

    @property
    def num_frames(self):
        return len(self)

    @property
    def source(self):
        return str(self.header.get("source", ""))

    @property
    def meta(self):
        return dict(self.header.get("meta") or {})

    def seconds(self, t_ns):
        """Times in seconds since the stream start."""
        return (np.asarray(t_ns, dtype=np.int64) - self.t0_ns) * 1e-9

    # -- optional files ---------------------------------------------------------------------------------------
    @functools.cached_property
    def groundtruth(self):
        """Poses T_WB as a TUM Trajectory with ``t`` in seconds since ``t0_ns`` (positions only, ``q_wxyz``
        None, from ``groundtruth_positions.csv``), or None."""
        path = self.path / "groundtruth.txt"
        if (self.path / POSITIONS_FILE).is_file():
            return read_position_csv(self.path / POSITIONS_FILE).trajectory(self.t0_ns)
        if not path.is_file():
            return None
        traj = read_tum(path)
        # TUM stores absolute seconds; subtract the start in integer ns first to keep precision.
        t0_s, t0_frac = divmod(self.t0_ns, 10**9)
        traj.t = (traj.t - t0_s) - t0_frac * 1e-9
        return traj

    @property
    def groundtruth_states_file(self):
        """The path of ``groundtruth_states.csv``, or None (to copy it without parsing it)."""
        path = self.path / "groundtruth_states.csv"
        return path if path.is_file() else None

    @property
    def run_groundtruth(self):
        """What a run folder carries of this ground truth: the path of ``groundtruth_states.csv`` (copied as
        is), else the poses or positions as NavStates (times on the input clock), else None."""
        if self.groundtruth_states_file is not None:
            return self.groundtruth_states_file
        if (self.path / POSITIONS_FILE).is_file():
            return read_position_csv(self.path / POSITIONS_FILE)
        if (self.path / "groundtruth.txt").is_file():
            return states_from_trajectory(read_tum(self.path / "groundtruth.txt"))
        return None

    @functools.cached_property
    def groundtruth_states(self):
        """NavStates (p, q, v, b_g, b_a at int64 ns), or None."""
        path = self.groundtruth_states_file
        return read_states_csv(path) if path is not None else None

    @functools.cached_property
    def initial_state(self):
        """The InitialState prior written by a simulator, or None."""
        path = self.path / "initial_state.yaml"
        return read_initial_state(path) if path.is_file() else None

    @functools.cached_property
    def landmarks(self):
        """True landmark positions ``(ids (M,), xyz (M, 3))`` of a simulation, or None."""
        path = self.path / "landmarks.csv"
        if not path.is_file():
            return None
        return read_landmarks_csv(path)

    # -- frame-by-frame iteration -----------------------------------------------------------------------------
    def __iter__(self):
        return self.frames()

    def frames(self, block_rows=BLOCK_ROWS):
        """Yield :class:`Frame` objects in order; observations are read ``block_rows`` lines at a time."""
        obs_path = self.path / "observations.csv"
        blocks = _ObservationBuffer(obs_path, iter_table(obs_path, OBS_SPEC, block_rows=block_rows), len(self))
        imu_bounds = np.searchsorted(self.imu.t_ns, self.frame_times_ns, side="right")
        previous = 0
        for k, t_ns in enumerate(self.frame_times_ns):
            obs = blocks.take(k)
            imu = self.imu.slice(previous, imu_bounds[k])
            previous = imu_bounds[k]
            yield Frame(index=k, t_ns=int(t_ns), t=(int(t_ns) - self.t0_ns) * 1e-9, landmark_ids=obs["landmark"],
                        uv_left=np.column_stack([obs["u0"], obs["v0"]]),
                        uv_right=np.column_stack([obs["u1"], obs["v1"]]), imu=imu)  # fmt: skip
        blocks.finish()


COUNT_FILES = {"frames": "frames.csv", "imu_samples": "imu.csv", "observations": "observations.csv"}


def _data_rows(path):
    """Lines of a CSV file that are neither blank nor a '#' header (a quick count; parsing comes later)."""
    rows = 0
    try:
        with open(path, "rb") as f:
            for line in f:
                stripped = line.strip()
                rows += bool(stripped) and not stripped.startswith(b"#")
    except OSError as exc:
        raise InputFileError(path, f"cannot read: {exc.strerror}") from exc
    return rows


def _check_counts(header_path, header, actual):
    """stream.yaml's record counts (when it has them) must match the files: a truncated copy is caught at once."""
    for key, count in actual.items():
        declared = header.get(key)
        if declared is None:
            continue
        if not isinstance(declared, int) or declared != count:
            raise InputFileError(header_path.parent / COUNT_FILES[key], f"holds {count} records, but stream.yaml's "
                                 f"field '{key}' is {declared!r} (a truncated or edited stream?)")  # fmt: skip


class _ObservationBuffer:
    """Hands out the observation rows of frame k, pulling parsed blocks as needed, and validates them."""

    def __init__(self, path, blocks, num_frames):
        self.path = path
        self.blocks = blocks
        self.num_frames = num_frames
        self.buffer = None
        self.exhausted = False

    def _pull(self):
        try:
            block = next(self.blocks)
        except StopIteration:
            self.exhausted = True
            return
        bad = block["frame"] >= self.num_frames
        if bad.any() or (block["frame"] < 0).any():
            k = int(np.argmax(bad | (block["frame"] < 0)))
            raise InputFileError(self.path, f"frame {block['frame'][k]} is not in frames.csv "
                                            f"(0..{self.num_frames - 1})", line=int(block["_line"][k]))  # fmt: skip
        half = np.isnan(block["u1"]) != np.isnan(block["v1"])
        if half.any():
            k = int(np.argmax(half))
            raise InputFileError(self.path, "u1 and v1 must both be numbers or both be nan",
                                 line=int(block["_line"][k]))  # fmt: skip
        if self.buffer is None or self.buffer["frame"].size == 0:
            self.buffer = block
        else:
            self.buffer = {key: np.concatenate([self.buffer[key], block[key]]) for key in block}

    def take(self, k):
        """Rows of frame k (the buffer holds frames >= k because the file is sorted by frame)."""
        while not self.exhausted and (self.buffer is None or self.buffer["frame"].size == 0
                                      or self.buffer["frame"][-1] <= k):  # fmt: skip
            self._pull()
        if self.buffer is None:
            return {key: np.empty(0) for key in ("landmark", "u0", "v0", "u1", "v1")}
        n = int(np.searchsorted(self.buffer["frame"], k, side="right"))
        rows = {key: values[:n] for key, values in self.buffer.items()}
        self.buffer = {key: values[n:] for key, values in self.buffer.items()}
        ids = rows["landmark"]
        if np.unique(ids).size != ids.size:
            order = np.argsort(ids, kind="stable")
            dup = order[1:][ids[order[1:]] == ids[order[:-1]]][0]
            raise InputFileError(self.path, f"landmark {ids[dup]} observed twice in frame {k}",
                                 line=int(rows["_line"][dup]))  # fmt: skip
        rows["landmark"] = ids.astype(np.int64)
        return rows

    def finish(self):
        """All rows must have been consumed (rows of unknown frames are reported when pulled)."""
        if self.buffer is not None and self.buffer["frame"].size:  # pragma: no cover - guarded by _pull
            raise InputFileError(self.path, "observations left after the last frame")


class StreamWriter:
    """Writes a stream directory; every file appears atomically, ``stream.yaml`` last (at :meth:`close`).

    ``with StreamWriter(out, calibration, source="...") as w: w.add_imu(...); w.add_frame(...)``; frames and IMU
    samples must come in increasing time. An exception inside the ``with`` leaves no partial stream behind.
    """

    def __init__(self, path, calibration, source="", meta=None):
        self.path = Path(path)
        self.path.mkdir(parents=True, exist_ok=True)
        with contextlib.suppress(FileNotFoundError):
            (self.path / "stream.yaml").unlink()  # an interrupted rewrite must not look complete
        self.calibration = calibration
        self.source = source
        self.meta = dict(meta or {})
        self._files = contextlib.ExitStack()
        self._imu = self._files.enter_context(atomic_write(self.path / "imu.csv"))
        self._frames = self._files.enter_context(atomic_write(self.path / "frames.csv"))
        self._obs = self._files.enter_context(atomic_write(self.path / "observations.csv"))
        write_imu_rows(self._imu, ImuSamples(np.empty(0, np.int64), np.empty((0, 3)), np.empty((0, 3))))
        self._frames.write("#frame,t_ns\n")
        self._obs.write("#" + ",".join(c.name for c in OBS_SPEC.columns) + "\n")
        self.num_frames = 0
        self.num_imu = 0
        self.num_observations = 0
        self._last_imu_ns = None
        self._last_frame_ns = None
        self._first_ns = []
        self._closed = False

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self.close()
        else:
            self._files.__exit__(exc_type, exc, tb)  # removes the temporary files
        return False

    def add_imu(self, t_ns, omega, accel):
        """Append IMU samples: ``t_ns`` (N,) int64, ``omega``, ``accel`` (N, 3); a single sample works too."""
        t_ns = np.atleast_1d(np.asarray(t_ns, dtype=np.int64))
        omega = np.asarray(omega, dtype=float).reshape(-1, 3)
        accel = np.asarray(accel, dtype=float).reshape(-1, 3)
        if not (t_ns.size == omega.shape[0] == accel.shape[0]):
            raise ValueError("add_imu: t_ns, omega and accel differ in length")
        if t_ns.size == 0:
            return
        times = np.concatenate(([self._last_imu_ns], t_ns)) if self._last_imu_ns is not None else t_ns
        if np.any(np.diff(times) <= 0):
            raise ValueError("add_imu: IMU timestamps must increase strictly")
        if not (np.isfinite(omega).all() and np.isfinite(accel).all()):
            raise ValueError("add_imu: NaN or infinite IMU value")
        write_imu_rows(self._imu, ImuSamples(t_ns, omega, accel), header=False)
        if self._last_imu_ns is None:
            self._first_ns.append(int(t_ns[0]))
        self._last_imu_ns = int(t_ns[-1])
        self.num_imu += t_ns.size

    def add_frame(self, t_ns, landmark_ids, uv_left, uv_right=None):
        """Append a frame: ids (N,), left pixels (N, 2), right pixels (N, 2) with NaN rows, or None (mono)."""
        t_ns = int(t_ns)
        ids = np.asarray(landmark_ids, dtype=np.int64).reshape(-1)
        uv_left = np.asarray(uv_left, dtype=float).reshape(-1, 2)
        uv_right = np.full_like(uv_left, np.nan) if uv_right is None else np.asarray(uv_right, float).reshape(-1, 2)
        if not (ids.size == uv_left.shape[0] == uv_right.shape[0]):
            raise ValueError("add_frame: ids and pixel arrays differ in length")
        if self._last_frame_ns is not None and t_ns <= self._last_frame_ns:
            raise ValueError(f"add_frame: frame time {t_ns} does not increase (previous {self._last_frame_ns})")
        if np.unique(ids).size != ids.size:
            raise ValueError(f"add_frame: a landmark id repeats in frame {self.num_frames}")
        if not np.isfinite(uv_left).all():
            raise ValueError("add_frame: NaN or infinite left pixel")
        if (np.isnan(uv_right[:, 0]) != np.isnan(uv_right[:, 1])).any():
            raise ValueError("add_frame: right pixel with one coordinate NaN")
        self._frames.write(f"{self.num_frames},{t_ns}\n")
        frame = np.full(ids.size, self.num_frames, dtype=np.int64)
        append_rows(self._obs, [frame, ids, uv_left[:, 0], uv_left[:, 1], uv_right[:, 0], uv_right[:, 1]],
                    OBS_FORMATS)  # fmt: skip
        if self._last_frame_ns is None:
            self._first_ns.append(t_ns)
        self._last_frame_ns = t_ns
        self.num_frames += 1
        self.num_observations += ids.size

    def set_groundtruth(self, states):
        """Write ``groundtruth.txt`` (TUM) and, when velocity and biases are known, ``groundtruth_states.csv``;
        positions only (no orientation): ``groundtruth_positions.csv``."""
        if not states.has_orientation:
            write_position_csv(self.path / POSITIONS_FILE, states)
            return
        write_groundtruth_tum(self.path / "groundtruth.txt", states)
        if states.is_full:
            write_states_csv(self.path / "groundtruth_states.csv", states)

    def set_initial_state(self, prior):
        write_initial_state(self.path / "initial_state.yaml", prior)

    def set_landmarks(self, ids, xyz):
        """Write the true landmark positions (simulations)."""
        write_landmarks_csv(self.path / "landmarks.csv", ids, xyz)

    def close(self):
        """Finish the IMU/frame/observation files, then write calibration.yaml and stream.yaml."""
        if self._closed:
            return
        self._closed = True
        self._files.close()
        write_stream_calibration(self.path / "calibration.yaml", self.calibration)
        header = {
            "format": FORMAT_NAME,
            "version": FORMAT_VERSION,
            "t0_ns": min(self._first_ns) if self._first_ns else 0,
            "frames": self.num_frames,
            "imu_samples": self.num_imu,
            "observations": self.num_observations,
            "source": self.source,
            "meta": self.meta,
        }
        with atomic_write(self.path / "stream.yaml") as f:
            yaml.safe_dump(header, f, sort_keys=False)
