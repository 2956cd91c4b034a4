"""Plain tables as CSV and Markdown (results of ``slamlens evaluate`` and ``slamlens reproduce``).

A table is a header (list of column names) and rows (lists of values). Floats are printed with ``digits``
significant digits; None prints as an empty CSV field and as "-" in Markdown (the papers' "no result").
"""

import csv
import io

from slamlens.io.atomic import atomic_write


def format_value(value, digits=4, missing=""):
    """One cell as text."""
    if value is None:
        return missing
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


def csv_text(header, rows, digits=6, comments=()):
    """CSV text with optional ``# comment`` lines first."""
    out = io.StringIO()
    for line in comments:
        out.write(f"# {line}\n")
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(header)
    for row in rows:
        writer.writerow([format_value(v, digits) for v in row])
    return out.getvalue()


def markdown_table(header, rows, digits=4):
    """A GitHub-flavoured Markdown table."""
    lines = ["| " + " | ".join(str(h) for h in header) + " |", "|" + "---|" * len(header)]
    for row in rows:
        lines.append("| " + " | ".join(format_value(v, digits, missing="-") for v in row) + " |")
    return "\n".join(lines) + "\n"


def write_text(path, text):
    """Write ``text`` to ``path`` atomically."""
    with atomic_write(path) as f:
        f.write(text)
