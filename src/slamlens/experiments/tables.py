"""Result tables of the reproductions: Markdown + CSV, with the command, version and seeds that made them and
the papers' published numbers (``<shared data>/published/*.csv``) printed beside ours.

A published CSV has ``#`` comment lines (its caption) and a header; empty cells mean "no result reported".
``with_published`` joins it to our rows on key columns: every value column we share with the paper gets a
``<column> (paper)`` column right after ours.
"""

import csv
import shlex
import sys
from collections import Counter
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

from slamlens.datasets.paths import shared_data_dir
from slamlens.io.errors import InputFileError
from slamlens.io.tables import csv_text, markdown_table, write_text
from slamlens.io.text import read_input_text
from slamlens.version import __version__, git_commit

PAPER_SUFFIX = " (paper)"


@dataclass
class Table:
    header: list
    rows: list
    notes: list = field(default_factory=list)  # caption lines


def _cell(text):
    text = text.strip()
    if text == "":
        return None
    try:
        return float(text)
    except ValueError:
        return text


def read_published(name, data_dir=None):
    """The published table ``name`` (file stem, e.g. "p1_table1_ate") from the shared data."""
    folder = Path(data_dir) if data_dir else shared_data_dir() / "published"
    path = folder / f"{name}.csv"
    lines = read_input_text(path).splitlines()
    notes = [line.lstrip("# ").rstrip() for line in lines if line.startswith("#")]
    body = [(n, line) for n, line in enumerate(lines, start=1) if line.strip() and not line.startswith("#")]
    if not body:
        raise InputFileError(path, "no header row")
    header = next(csv.reader([body[0][1]]))
    rows = []
    for number, line in body[1:]:
        cells = next(csv.reader([line]))
        if len(cells) != len(header):
            raise InputFileError(path, f"expected {len(header)} columns like the header, got {len(cells)}", line=number)
        rows.append([_cell(c) for c in cells])
    return Table(header=[h.strip() for h in header], rows=rows, notes=notes)


def with_published(ours, published, keys):
    """Our table with the paper's value beside each shared value column, matched on the ``keys`` columns."""
    missing = [k for k in keys if k not in ours.header or k not in published.header]
    if missing:
        raise ValueError(f"key column(s) {missing} missing from our table or the published one")
    lookup = {tuple(row[published.header.index(k)] for k in keys): row for row in published.rows}
    shared = [c for c in ours.header if c in published.header and c not in keys]
    header = []
    for column in ours.header:
        header.append(column)
        if column in shared:
            header.append(column + PAPER_SUFFIX)
    rows = []
    for row in ours.rows:
        paper = lookup.get(tuple(row[ours.header.index(k)] for k in keys))
        merged = []
        for column, value in zip(ours.header, row):
            merged.append(value)
            if column in shared:
                merged.append(paper[published.header.index(column)] if paper else None)
        rows.append(merged)
    return Table(header=header, rows=rows, notes=list(ours.notes) + [f"paper: {n}" for n in published.notes])


def provenance(seeds, command=None, run_commits=()):
    """What made a table: the command line, slamlens version (and git commit when known), seeds, UTC time, and
    ``run_commits``: the commit (or None: not recorded) that made each of its runs, cached ones included."""
    return {
        "command": command or shlex.join(["slamlens", *sys.argv[1:]]),
        "version": __version__,
        "git": git_commit(),
        "seeds": sorted({int(s) for s in seeds}),
        "date": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC"),
        "run_commits": dict(Counter(run_commits).most_common()),
    }


def _run_commits_text(counts):
    """``runs made at git a76ea49 (534), git bafae49 (200), an unrecorded commit (71)``, most runs first."""
    parts = [f"git {c} ({n})" if c else f"an unrecorded commit ({n})" for c, n in counts.items()]
    return "runs made at " + ", ".join(parts)


def _seed_text(seeds):
    """Seeds compactly: ``0-99`` for a contiguous range, else the list."""
    if seeds and seeds == list(range(seeds[0], seeds[-1] + 1)) and len(seeds) > 2:
        return f"{seeds[0]}-{seeds[-1]}"
    return ", ".join(str(s) for s in seeds)


def write_table(out_dir, name, title, table, made_by, digits=4):
    """Write ``<name>.md`` and ``<name>.csv`` into ``out_dir``; ``made_by`` is a provenance() dict."""
    out_dir = Path(out_dir)
    facts = [
        f"command: {made_by['command']}",
        f"slamlens {made_by['version']}" + (f" (git {made_by['git']})" if made_by.get("git") else ""),
        f"seeds: {_seed_text(made_by['seeds'])}",
        f"date: {made_by['date']}",
    ]
    if made_by.get("run_commits"):
        facts.append(_run_commits_text(made_by["run_commits"]))
    md = [f"# {title}", "", markdown_table(table.header, table.rows, digits)]
    md += [f"- {n}" for n in table.notes] + [""] + [f"Made by `{made_by['command']}`; " + "; ".join(facts[1:]) + "."]
    write_text(out_dir / f"{name}.md", "\n".join(md) + "\n")
    write_text(out_dir / f"{name}.csv", csv_text(table.header, table.rows, digits=digits + 2,
                                                 comments=[title, *facts, *table.notes]))  # fmt: skip
    return out_dir / f"{name}.md", out_dir / f"{name}.csv"
