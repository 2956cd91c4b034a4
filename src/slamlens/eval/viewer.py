"""The 3-D view of runs with rerun (``rerun-sdk``): estimated and ground-truth trajectories, the landmarks a run
recorded, the covariance ellipsoid of the newest position, and per-frame ATE / NEES / timing as plots.

Entities (timeline ``t``, seconds since the first frame of the first run):

- ``world/groundtruth`` (static line strip) and ``world/<run>/trajectory`` (static, the se3-aligned estimate
  when the run has ground truth, else as estimated); ``world/<run>/landmarks`` (static points, from the run's
  ``landmarks.csv``);
- per frame ``world/<run>/pose`` (the current position) and ``world/<run>/covariance`` (the 3-sigma ellipsoid of
  the position block of the frame's covariance, rotated by the alignment);
- per frame ``plots/<run>/ate_m``, ``plots/<run>/nees_position``, ``plots/<run>/ms_per_frame``.
"""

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


def log_runs(recording, runs):
    """Log RunSummary objects (:func:`slamlens.eval.report_html.summarize_run`) into a rerun RecordingStream."""
    from slamlens import lie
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
            recording.log(f"{name}/pose", rr.Points3D([position], radii=0.05))
            t_ns = int(round(t * 1e9))
            if t_ns in covariance:
                half, axes = position_ellipsoid(covariance[t_ns], R_align)
                q = lie.rot_to_quat(axes)  # w, x, y, z
                recording.log(f"{name}/covariance", rr.Ellipsoids3D(centers=[position], half_sizes=[half],
                              quaternions=[rr.Quaternion(xyzw=[q[1], q[2], q[3], q[0]])]))  # fmt: skip
            if round(float(t), 6) in errors:
                recording.log(f"plots/{r.label}/ate_m", rr.Scalars(float(errors[round(float(t), 6)])))
            if nees_t0 is not None and round(float(t - nees_t0), 6) in nees:
                recording.log(f"plots/{r.label}/nees_position", rr.Scalars(float(nees[round(float(t - nees_t0), 6)])))
            if k < r.frame_ms.size:
                recording.log(f"plots/{r.label}/ms_per_frame", rr.Scalars(float(r.frame_ms[k])))


def view_runs(run_dirs, save=None, spawn=True, application="slamlens"):
    """Show run folders in the rerun viewer (``spawn``), or write the recording to ``save`` (an .rrd file)."""
    from slamlens.eval.report_html import summarize_run

    rr = _rerun()
    runs = [summarize_run(d) for d in run_dirs]
    labels = [r.label for r in runs]
    for k, r in enumerate(runs):
        if labels.count(r.label) > 1:
            r.label = f"{r.label}_{k}"
    recording = rr.RecordingStream(application)
    if save is not None:
        recording.save(str(save))
    elif spawn:
        recording.spawn()
    log_runs(recording, runs)
    recording.flush()
    return runs
