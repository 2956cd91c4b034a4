"""The measurement stream on disk (DESIGN.md Sec. 4): one directory read by every estimator and peer.

Files (times are int64 nanoseconds; CSV headers start with ``#``; docs/stream-format.md is the
reference):

- ``stream.yaml``       format/version, ``t0_ns`` (the stream start), counts, source, free-form ``meta``;
                        written last, so its presence marks a complete stream.
- ``calibration.yaml``  cameras, IMU noise, gravity, pixel sigma (:mod:`slamlens.io.stream_calibration`).
- ``imu.csv``           ``#t_ns,wx,wy,wz,ax,ay,az``.
- ``frames.csv``        ``#frame,t_ns``, frames numbered 0, 1, 2, ... (a frame may have no observations).
- ``observations.csv``  ``#frame,landmark,camera,u,v``: one row per pixel, sorted by frame; ``camera`` indexes
                        ``calibration.yaml``'s cameras (0 = left, 1 = right, ...). A landmark may be seen by any
                        subset of the cameras (a right-only observation is a single row with camera 1), at most
                        once per camera and frame. Version 1 streams (``#frame,landmark,u0,v0,u1,v1``, a left
                        pixel in every row) are still read, as the same per-camera rows.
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
FORMAT_VERSION = 2
READABLE_VERSIONS = (1, 2)
FRAME_SPEC = TableSpec(tuple(columns("frame:int,t_ns:int")), order=(("frame", "strict"), ("t_ns", "strict")))
OBS_SPEC = TableSpec(tuple(columns("frame:int,landmark:int,camera:int,u,v")), order=(("frame", "nondecreasing"),))
OBS_FORMATS = ["%d", "%d", "%d", "%.6f", "%.6f"]
# Version 1: one row per landmark with the left pixel and the right one or nan (no right-only observation).
OBS_SPEC_V1 = TableSpec(tuple(columns("frame:int,landmark:int,u0,v0,u1:float_or_nan,v1:float_or_nan")),
                        order=(("frame", "nondecreasing"),))  # fmt: skip
POSITIONS_FILE = "groundtruth_positions.csv"


@dataclass
class Frame:
    """One camera frame: observations and the IMU samples since the previous frame.

    ``landmark_ids`` (N,) int64, the landmarks seen in this frame, each once; ``uv`` (N, C, 2) their pixels in
    each of the stream's C cameras, NaN where that camera does not see the landmark (every landmark is seen by
    at least one camera). ``imu``: samples with previous frame time < t <= this frame's time (for frame 0: all
    samples up to it). ``t`` is seconds since the stream start ``t0_ns``.
    """

    index: int
    t_ns: int
    t: float
    landmark_ids: np.ndarray
    uv: np.ndarray
    imu: ImuSamples

    def __len__(self):
        return self.landmark_ids.size

    @property
    def seen(self):
        """(N, C) bool: which cameras see each landmark."""
        return np.isfinite(self.uv[:, :, 0])

    @property
    def num_pixels(self):
        """Pixel observations in this frame (rows of observations.csv)."""
        return int(self.seen.sum())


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
        if version not in READABLE_VERSIONS:
            raise InputFileError(header_path, f"format version {version!r} is not supported (this slamlens reads "
                                              f"versions {', '.join(map(str, READABLE_VERSIONS))})")  # fmt: skip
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
    def version(self):
        return int(self.header["version"])

    @property
    def num_cameras(self):
        return len(self.calibration.cameras)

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
        spec = OBS_SPEC if self.version == 2 else OBS_SPEC_V1
        blocks = _ObservationBuffer(obs_path, spec, iter_table(obs_path, spec, block_rows=block_rows), len(self))
        to_pixels = _pixels_v2 if self.version == 2 else _pixels_v1
        imu_bounds = np.searchsorted(self.imu.t_ns, self.frame_times_ns, side="right")
        previous = 0
        for k, t_ns in enumerate(self.frame_times_ns):
            ids, uv = to_pixels(blocks.take(k), self.num_cameras, obs_path, k)
            imu = self.imu.slice(previous, imu_bounds[k])
            previous = imu_bounds[k]
            yield Frame(index=k, t_ns=int(t_ns), t=(int(t_ns) - self.t0_ns) * 1e-9, landmark_ids=ids, uv=uv,
                        imu=imu)  # fmt: skip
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


def _pixels_v2(rows, num_cameras, path, k):
    """One frame's per-camera rows -> (landmark ids in order of first appearance, (N, C, 2) pixels)."""
    cams = rows["camera"]
    bad = (cams < 0) | (cams >= num_cameras)
    if bad.any():
        j = int(np.argmax(bad))
        raise InputFileError(path, f"camera {cams[j]} of landmark {rows['landmark'][j]} is not in calibration.yaml "
                                   f"(cameras 0..{num_cameras - 1})", line=int(rows["_line"][j]))  # fmt: skip
    unique, first, inverse = np.unique(rows["landmark"], return_index=True, return_inverse=True)
    rank = np.empty(unique.size, dtype=np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(unique.size)
    slot = rank[inverse]
    key = slot * num_cameras + cams
    if np.unique(key).size != key.size:
        order = np.argsort(key, kind="stable")
        j = order[1:][key[order[1:]] == key[order[:-1]]][0]
        raise InputFileError(path, f"landmark {rows['landmark'][j]} observed twice by camera {cams[j]} in frame {k}",
                             line=int(rows["_line"][j]))  # fmt: skip
    uv = np.full((unique.size, num_cameras, 2), np.nan)
    uv[slot, cams, 0] = rows["u"]
    uv[slot, cams, 1] = rows["v"]
    return unique[np.argsort(first, kind="stable")].astype(np.int64), uv


def _pixels_v1(rows, num_cameras, path, k):
    """A version-1 frame (left pixel, right pixel or nan per row) -> the same arrays as :func:`_pixels_v2`."""
    half = np.isnan(rows["u1"]) != np.isnan(rows["v1"])
    if half.any():
        j = int(np.argmax(half))
        raise InputFileError(path, "u1 and v1 must both be numbers or both be nan", line=int(rows["_line"][j]))
    ids = rows["landmark"]
    if np.unique(ids).size != ids.size:
        order = np.argsort(ids, kind="stable")
        j = order[1:][ids[order[1:]] == ids[order[:-1]]][0]
        raise InputFileError(path, f"landmark {ids[j]} observed twice in frame {k}", line=int(rows["_line"][j]))
    if num_cameras < 2 and np.isfinite(rows["u1"]).any():
        j = int(np.argmax(np.isfinite(rows["u1"])))
        raise InputFileError(path, "a right pixel in a stream whose calibration.yaml has one camera",
                             line=int(rows["_line"][j]))  # fmt: skip
    uv = np.full((ids.size, num_cameras, 2), np.nan)
    uv[:, 0] = np.column_stack([rows["u0"], rows["v0"]])
    if num_cameras > 1:
        uv[:, 1] = np.column_stack([rows["u1"], rows["v1"]])
    return ids.astype(np.int64), uv


class _ObservationBuffer:
    """Hands out the observation rows of frame k, pulling parsed blocks as needed, and validates them."""

    def __init__(self, path, spec, blocks, num_frames):
        self.path = path
        self.spec = spec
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
        if self.buffer is None or self.buffer["frame"].size == 0:
            self.buffer = block
        else:
            self.buffer = {key: np.concatenate([self.buffer[key], block[key]]) for key in block}

    def take(self, k):
        """Rows of frame k as column arrays (the buffer holds frames >= k: the file is sorted by frame)."""
        while not self.exhausted and (self.buffer is None or self.buffer["frame"].size == 0
                                      or self.buffer["frame"][-1] <= k):  # fmt: skip
            self._pull()
        if self.buffer is None:
            empty = {c.name: np.empty(0, dtype=np.int64 if c.kind == "int" else float) for c in self.spec.columns}
            return {"_line": np.empty(0, dtype=np.int64), **empty}
        n = int(np.searchsorted(self.buffer["frame"], k, side="right"))
        rows = {key: values[:n] for key, values in self.buffer.items()}
        self.buffer = {key: values[n:] for key, values in self.buffer.items()}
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

    def add_frame(self, t_ns, landmark_ids, *uv):
        """Append a frame: ids (N,) and one (N, 2) pixel array per camera, in calibration order (left, right,
        ...), NaN rows where that camera does not see the landmark; a camera left out (or None) sees none.
        Every landmark must be seen by at least one camera. ``add_frame(t, ids, frame.uv)`` with an (N, C, 2)
        array (a :class:`Frame`'s) works too."""
        t_ns = int(t_ns)
        ids = np.asarray(landmark_ids, dtype=np.int64).reshape(-1)
        pixels = self._per_camera_pixels(ids.size, uv)
        if self._last_frame_ns is not None and t_ns <= self._last_frame_ns:
            raise ValueError(f"add_frame: frame time {t_ns} does not increase (previous {self._last_frame_ns})")
        if np.unique(ids).size != ids.size:
            raise ValueError(f"add_frame: a landmark id repeats in frame {self.num_frames}")
        seen = np.isfinite(pixels).all(axis=2)
        if (np.isnan(pixels).any(axis=2) & ~np.isnan(pixels).all(axis=2)).any() or np.isinf(pixels).any():
            raise ValueError(f"add_frame: a pixel of frame {self.num_frames} has one coordinate NaN or is infinite")
        if ids.size and not seen.any(axis=1).all():
            lid = ids[int(np.argmin(seen.any(axis=1)))]
            raise ValueError(f"add_frame: landmark {lid} of frame {self.num_frames} has no pixel in any camera")
        self._frames.write(f"{self.num_frames},{t_ns}\n")
        rows, cams = np.nonzero(seen)  # landmark-major: a landmark's cameras are adjacent, in camera order
        frame = np.full(rows.size, self.num_frames, dtype=np.int64)
        append_rows(self._obs, [frame, ids[rows], cams, pixels[rows, cams, 0], pixels[rows, cams, 1]], OBS_FORMATS)
        if self._last_frame_ns is None:
            self._first_ns.append(t_ns)
        self._last_frame_ns = t_ns
        self.num_frames += 1
        self.num_observations += rows.size

    def _per_camera_pixels(self, n, uv):
        """The (N, C, 2) pixel array of add_frame's arguments (C = the calibration's cameras)."""
        num_cameras = len(self.calibration.cameras)
        if len(uv) == 1 and uv[0] is not None and np.ndim(uv[0]) == 3:
            uv = tuple(np.moveaxis(np.asarray(uv[0], float), 1, 0))
        if any(camera_uv is not None for camera_uv in uv[num_cameras:]):
            raise ValueError(f"add_frame: pixels of {len(uv)} cameras, the calibration has {num_cameras}")
        pixels = np.full((n, num_cameras, 2), np.nan)
        for c, camera_uv in enumerate(uv[:num_cameras]):
            if camera_uv is None:
                continue
            camera_uv = np.asarray(camera_uv, dtype=float).reshape(-1, 2)
            if camera_uv.shape[0] != n:
                raise ValueError(f"add_frame: {n} landmark ids but {camera_uv.shape[0]} pixels of camera {c}")
            pixels[:, c] = camera_uv
        return pixels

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
