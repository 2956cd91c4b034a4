"""What every experiment writes beside its numbers: provenance, the quick-mode caption, sizes used, and the
``slamlens report`` page a table row links to."""

from pathlib import Path

from slamlens.experiments.run_spec import safe_name
from slamlens.experiments.tables import provenance

REPORTS_DIR = "reports"
REPORT_NOTE = ("report: the row's runs as one `slamlens report` page (top-view trajectories, error and NEES over "
               "time, timing, settings)")


def made_by(options, seeds, records=()):
    """The table's provenance; ``records`` (RunRecords) tell which commit made each run, cached ones included."""
    return provenance(seeds, options.command, [r.commit for r in records if r.status != "error"])


def size_notes(options, **sizes):
    """Caption lines: the sizes the experiment ran with, and a loud mark when it is a quick reproduction."""
    text = ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in sizes.items())
    notes = [f"sizes: {text}"]
    if options.quick:
        notes.insert(0, "QUICK reproduction (--quick): few runs, short streams, few landmarks, a subset of the "
                        "inputs; a smoke test of the pipeline, not comparable with the paper")  # fmt: skip
    return notes


def row_report(out, name, title, records, text="report"):
    """Write ``OUT/reports/<name>.html``, ``slamlens report``'s page of the runs among ``records`` (RunRecords)
    that wrote a trajectory, and return the Markdown link ``[text](reports/<name>.html)`` that a table row in
    ``OUT`` holds; None when no run did (a crashed run has nothing to show)."""
    from slamlens.eval.report_html import write_report

    run_dirs = [r.run_dir for r in records if r.status != "error" and (Path(r.run_dir) / "trajectory.txt").is_file()]
    if not run_dirs:
        return None
    path = Path(out) / REPORTS_DIR / f"{safe_name(name)}.html"
    path.parent.mkdir(parents=True, exist_ok=True)
    write_report(run_dirs, path, title=title)
    return f"[{text}]({REPORTS_DIR}/{path.name})"
