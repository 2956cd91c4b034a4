"""``slamlens report``'s page: one self-contained HTML file (figures embedded as base64 PNG, no scripts, no
external files) summarizing run folders: a table of the runs (status, ATE, NEES, timing), the figures of
:mod:`slamlens.eval.report_figures`, and each run's settings."""

import base64
import html
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slamlens.eval.report_figures import FIGURES
from slamlens.io.atomic import atomic_write

CAPTIONS = {
    "trajectories": "Top view of the estimated trajectories, aligned to the ground truth where the run has one.",
    "error": "Translation error against the ground truth over time.",
    "nees": "Position and orientation NEES per frame, with the 95 % chi-square band of a single run.",
    "timing": "Histogram of the per-frame processing time.",
}
STYLE = ("body{font-family:sans-serif;max-width:1000px;margin:2em auto;color:#222}"
         "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px;text-align:left}"
         "th{background:#eee}figure{margin:1.5em 0}img{max-width:100%}figcaption{color:#555}")  # fmt: skip


@dataclass
class RunSummary:
    """What the page shows of one run folder; ``ate`` / ``nees`` are None (with ``notes`` saying why)."""

    directory: Path
    label: str
    info: dict
    trajectory: object
    ate: object
    nees: object
    frame_ms: np.ndarray
    notes: list


def summarize_run(run_dir, label=None):
    """Read a run folder and compute its ATE (se3) and single-run NEES where it has what they need."""
    from slamlens.eval.ate import absolute_trajectory_error
    from slamlens.eval.inputs import load_reference
    from slamlens.eval.monte_carlo import monte_carlo, run_errors
    from slamlens.io.run_output import read_run_output
    from slamlens.io.errors import InputFileError

    run = read_run_output(run_dir)
    notes, ate, nees = [], None, None
    if run.trajectory is None or len(run.trajectory.t) == 0:
        raise InputFileError(run.directory, "run has no trajectory.txt (no frame was estimated)")
    try:
        ate = absolute_trajectory_error(load_reference(None, run.directory), run.trajectory)
    except (InputFileError, ValueError) as exc:
        notes.append(f"no ATE: {exc}")
    try:
        # Position and orientation NEES need poses only (a TUM ground truth is enough).
        nees = monte_carlo([run_errors(run.directory)], max_final_position_error=np.inf)
    except (InputFileError, ValueError) as exc:
        notes.append(f"no NEES: {exc}")
    frame_ms = np.asarray(run.timing.get("per_frame_seconds", []), dtype=float) * 1e3
    return RunSummary(directory=run.directory, label=label or run.directory.name, info=run.info,
                      trajectory=run.trajectory, ate=ate, nees=nees, frame_ms=frame_ms, notes=notes)  # fmt: skip


def _cell(value, fmt="{:.4g}"):
    if value is None:
        return "<td>-</td>"
    return f"<td>{html.escape(fmt.format(value) if isinstance(value, float) else str(value))}</td>"


def _runs_table(runs):
    head = ("run", "estimator", "status", "frames", "ATE RMSE [m]", "ATE RMSE [deg]", "NEES position (mean)",
            "NEES orientation (mean)", "median ms/frame", "notes")  # fmt: skip
    rows = []
    for r in runs:
        cells = [
            _cell(r.label), _cell(r.info.get("estimator")), _cell(r.info.get("status")), _cell(len(r.trajectory.t)),
            _cell(r.ate.translation_rmse_m if r.ate else None), _cell(r.ate.rotation_rmse_deg if r.ate else None),
            _cell(float(np.mean(r.nees.nees["position"])) if r.nees else None),
            _cell(float(np.mean(r.nees.nees["orientation"])) if r.nees else None),
            _cell(float(np.median(r.frame_ms)) if r.frame_ms.size else None), _cell("; ".join(r.notes) or None),
        ]  # fmt: skip
        rows.append("<tr>" + "".join(cells) + "</tr>")
    header = "<tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in head) + "</tr>"
    return f"<table>{header}{''.join(rows)}</table>"


def _settings(run):
    settings = run.info.get("settings", {})
    rows = "".join(f"<tr><td>{html.escape(str(k))}</td><td>{html.escape(json.dumps(v))}</td></tr>"
                   for k, v in sorted(settings.items()))  # fmt: skip
    facts = {k: run.info.get(k) for k in ("input", "seed", "git_commit", "message") if run.info.get(k)}
    fact_rows = "".join(f"<tr><td>{html.escape(k)}</td><td>{html.escape(str(v))}</td></tr>" for k, v in facts.items())
    summary = html.escape(f"{run.label} ({run.info.get('estimator')})")
    return (f"<details><summary>{summary} settings</summary><table><tr><th>setting</th><th>value</th></tr>"
            f"{fact_rows}{rows}</table></details>")


def figure_html(name, png):
    data = base64.b64encode(png).decode("ascii")
    return (f'<figure id="{name}"><img src="data:image/png;base64,{data}" alt="{html.escape(CAPTIONS[name])}">'
            f"<figcaption>{html.escape(CAPTIONS[name])}</figcaption></figure>")


def report_page(runs, title="slamlens report"):
    """The page (a str) of RunSummary objects: which figures it holds depends on what the runs have."""
    names = ["trajectories", "timing"]
    if any(r.ate is not None for r in runs):
        names.insert(1, "error")
    if any(r.nees is not None for r in runs):
        names.insert(-1, "nees")
    figures = "".join(figure_html(name, FIGURES[name](runs)) for name in names)
    settings = "".join(_settings(r) for r in runs)
    return (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title>'
            f"<style>{STYLE}</style></head><body><h1>{html.escape(title)}</h1>{_runs_table(runs)}{figures}"
            f"<h2>Run settings</h2>{settings}</body></html>\n")


def write_report(run_dirs, out, title="slamlens report"):
    """Write the page for ``run_dirs`` to ``out``; returns the figure names it holds."""
    runs = [summarize_run(d) for d in run_dirs]
    page = report_page(runs, title)
    with atomic_write(Path(out)) as f:
        f.write(page)
    return [name for name in FIGURES if f'<figure id="{name}">' in page]
