"""The 3-D view of runs with rerun (``rerun-sdk``): estimated and ground-truth trajectories, the landmarks a run
recorded, the covariance ellipsoid of the newest position, and per-frame ATE / NEES / timing as plots.

Entities (timeline ``t``, seconds since the first frame of the first run):

- ``world/groundtruth`` (static line strip) and ``world/<run>/trajectory`` (static, the se3-aligned estimate
  when the run has ground truth, else as estimated); ``world/<run>/landmarks`` (static points, from the run's
  ``landmarks.csv``);
- per frame ``world/<run>/pose`` (the current position) and ``world/<run>/covariance`` (the 3-sigma ellipsoid of
  the position block of the frame's covariance, rotated by the alignment);
- per frame ``plots/<run>/ate_m``, ``plots/<run>/nees_position``, ``plots/<run>/ms_per_frame``;
- while a run goes (``slamlens run --view``, :class:`LiveView`): per frame ``live/<run>/pose``,
  ``live/<run>/covariance`` (as estimated, not aligned) and ``plots/<run>/backend_ms``.
"""

import os
import sys
from pathlib import Path

import numpy as np

from slamlens.eval.state_error import POSITION

SIGMAS = 3.0  # ellipsoid half-axes in standard deviations


def _rerun():
    try:
        import rerun
    except ImportError as exc:
        raise RuntimeError("the viewer needs rerun: pip install 'slamlens[view]' (rerun-sdk)") from exc
    return rerun


def position_ellipsoid(covariance, R=np.eye(3)):
    """Half-sizes (3,) and rotation (3x3) of the SIGMAS ellipsoid of a 15x15 covariance's position block,
    rotated by the alignment ``R``."""
    block = covariance[np.ix_(POSITION, POSITION)]
    values, vectors = np.linalg.eigh(0.5 * (block + block.T))
    if np.linalg.det(vectors) < 0:
        vectors[:, 0] = -vectors[:, 0]
    return SIGMAS * np.sqrt(np.clip(values, 0.0, None)), R @ vectors


def read_landmarks(run_dir):
    """The run's recorded landmarks (``landmarks.csv``: ``#landmark,x,y,z``) as (ids, points), or None."""
    from slamlens.io.landmarks import read_landmarks_csv

    path = Path(run_dir) / "landmarks.csv"
    return read_landmarks_csv(path) if path.is_file() else None


def log_pose(recording, name, position, covariance=None, R=np.eye(3)):
    """``name/pose`` (the position) and, given the frame's 15x15 covariance, ``name/covariance`` (its SIGMAS
    ellipsoid, rotated by the alignment ``R``) at the recording's current time."""
    from slamlens import lie

    rr = _rerun()
    recording.log(f"{name}/pose", rr.Points3D([position], radii=0.05))
    if covariance is not None:
        half, axes = position_ellipsoid(covariance, R)
        q = lie.rot_to_quat(axes)  # w, x, y, z
        recording.log(f"{name}/covariance", rr.Ellipsoids3D(centers=[position], half_sizes=[half],
                      quaternions=[rr.Quaternion(xyzw=[q[1], q[2], q[3], q[0]])]))  # fmt: skip


def log_runs(recording, runs):
    """Log RunSummary objects (:func:`slamlens.eval.report_html.summarize_run`) into a rerun RecordingStream."""
    from slamlens.io.run_output import read_run_output

    rr = _rerun()
    t0 = min(float(r.trajectory.t[0]) for r in runs)
    reference = next((r.ate for r in runs if r.ate is not None), None)
    if reference is not None:
        recording.log("world/groundtruth", rr.LineStrips3D([reference.ref.p], colors=[[200, 200, 200]]), static=True)
    for r in runs:
        name = f"world/{r.label}"
        align = r.ate.alignment if r.ate is not None else None
        transform = (lambda p: p) if align is None else (lambda p: (align.s * (align.R @ p.T)).T + align.t)
        p = transform(r.trajectory.p)
        recording.log(f"{name}/trajectory", rr.LineStrips3D([p]), static=True)
        landmarks = read_landmarks(r.directory)
        if landmarks is not None:
            recording.log(f"{name}/landmarks", rr.Points3D(transform(landmarks[1]), radii=0.02), static=True)
        run = read_run_output(r.directory)
        covariance = {}
        if run.covariance is not None:
            covariance = dict(zip(run.covariance.t_ns.tolist(), run.covariance.covariance))
        errors = {} if r.ate is None else dict(zip(np.round(r.ate.errors.t, 6), r.ate.errors.translation_m))
        nees = {} if r.nees is None else dict(zip(np.round(r.nees.t, 6), r.nees.nees["position"]))
        nees_t0 = None if r.nees is None else float(run.states.t[0]) if run.states is not None else None
        R_align = np.eye(3) if align is None else align.R
        for k, (t, position) in enumerate(zip(r.trajectory.t, p)):
            recording.set_time("t", duration=float(t - t0))
            log_pose(recording, name, position, covariance.get(int(round(t * 1e9))), R_align)
            if round(float(t), 6) in errors:
                recording.log(f"plots/{r.label}/ate_m", rr.Scalars(float(errors[round(float(t), 6)])))
            if nees_t0 is not None and round(float(t - nees_t0), 6) in nees:
                recording.log(f"plots/{r.label}/nees_position", rr.Scalars(float(nees[round(float(t - nees_t0), 6)])))
            if k < r.frame_ms.size:
                recording.log(f"plots/{r.label}/ms_per_frame", rr.Scalars(float(r.frame_ms[k])))


def has_display():
    """Whether a viewer window can open here (an X11 or Wayland display on Linux; always on macOS and Windows)."""
    if sys.platform in ("darwin", "win32"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def open_recording(save=None, spawn=True, application="slamlens"):
    """A rerun RecordingStream writing to ``save`` (an .rrd file), else sent to a spawned viewer (``spawn``)."""
    recording = _rerun().RecordingStream(application)
    if save is not None:
        recording.save(str(save))
    elif spawn:
        recording.spawn()
    return recording


def summarize_runs(run_dirs):
    """RunSummary of each run folder, labels made unique (``swf``, ``swf_1``) for their entity paths."""
    from slamlens.eval.report_html import summarize_run

    runs = [summarize_run(d) for d in run_dirs]
    labels = [r.label for r in runs]
    for k, r in enumerate(runs):
        if labels.count(r.label) > 1:
            r.label = f"{r.label}_{k}"
    return runs


def view_runs(run_dirs, save=None, spawn=True, application="slamlens"):
    """Show run folders in the rerun viewer (``spawn``), or write the recording to ``save`` (an .rrd file)."""
    runs = summarize_runs(run_dirs)
    recording = open_recording(save, spawn, application)
    log_runs(recording, runs)
    recording.flush()
    return runs


class LiveView:
    """A run streamed to rerun as it goes: the per-frame hook of ``run_stream`` (``on_frame``).

    Each processed frame logs, on the timeline ``t`` (seconds since the run's first frame), the causal estimate
    as ``live/<label>/pose`` with its ``live/<label>/covariance`` ellipsoid (in the estimator's world frame: the
    alignment to a ground truth needs the whole run) and ``plots/<label>/backend_ms`` (the C++ engine's time).
    :meth:`finish` appends the finished run folder's full view (:func:`log_runs`: aligned trajectory, ground
    truth, landmarks, ATE / NEES / timing plots) to the same recording."""

    def __init__(self, label, save=None, spawn=True, application="slamlens"):
        self.label = label
        self.recording = open_recording(save, spawn, application)
        self.frames = 0
        self._t0_ns = None

    def __call__(self, frame, out):
        rr = _rerun()
        if self._t0_ns is None:
            self._t0_ns = frame.t_ns
        self.recording.set_time("t", duration=(frame.t_ns - self._t0_ns) * 1e-9)
        log_pose(self.recording, f"live/{self.label}", np.asarray(out.p, dtype=float), np.asarray(out.covariance))
        self.recording.log(f"plots/{self.label}/backend_ms", rr.Scalars(1e3 * float(out.seconds)))
        self.frames += 1

    def finish(self, run_dir=None):
        """Log the finished run folder ``run_dir`` (if given) and flush the recording."""
        if run_dir is not None:
            runs = summarize_runs([run_dir])
            runs[0].label = self.label
            log_runs(self.recording, runs)
        self.recording.flush()
