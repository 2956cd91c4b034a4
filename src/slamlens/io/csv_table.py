"""Validated reading of the comma-separated tables slamlens and EuRoC use (IMU, image lists, states, observations).

Every table is a header line (``#name,name,...``) followed by rows of a fixed number of fields. Rows are parsed
in blocks with numpy (fast path); when a block fails, the rows are re-parsed one by one to name the exact line.
Every problem is an :class:`InputFileError` naming the file, the line and what was expected:

- a header with fewer (or other) columns than expected: missing columns;
- a row with a different number of fields, or a field that is not a number;
- NaN or infinite values (allowed only in ``float_or_nan`` columns);
- timestamps that repeat or go backwards (``order`` argument);
- a truncated last line: the file does not end with a newline (files slamlens writes always do) or the last
  row is incomplete.
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slamlens.io.errors import InputFileError
from slamlens.io.text import open_input

KINDS = ("int", "float", "float_or_nan", "str")


@dataclass(frozen=True)
class Column:
    """One column: its header name and kind (``int`` int64, ``float``, ``float_or_nan``, ``str``)."""

    name: str
    kind: str = "float"


def columns(spec):
    """Columns from ``"t_ns:int,wx,wy"`` shorthand (kind defaults to float)."""
    result = []
    for item in spec.split(","):
        name, _, kind = item.partition(":")
        result.append(Column(name, kind or "float"))
        if result[-1].kind not in KINDS:
            raise ValueError(f"unknown column kind {kind!r}")
    return result


@dataclass(frozen=True)
class TableSpec:
    """How to read one table.

    ``header``: ``"names"`` (header must list exactly these names), ``"count"`` (a header with this many fields,
    any names: EuRoC's), or ``"optional"`` (a ``#`` header line is skipped if present, checked by count).
    ``order``: ``{column: "strict" | "nondecreasing"}`` checked across the whole file.
    ``require_newline``: the file must end with a newline (set for files slamlens writes, so that a cut-off
    last line is detected even when it happens to parse).
    """

    columns: tuple
    header: str = "names"
    order: tuple = ()
    require_newline: bool = True


def time_table_spec(cols, external=False):
    """A table keyed by strictly increasing ``t_ns``: written by slamlens (``external=False``: header names
    checked, final newline required) or by EuRoC (``external=True``: header checked by count, any final newline)."""
    return TableSpec(tuple(cols), header="count" if external else "names", order=(("t_ns", "strict"),),
                     require_newline=not external)  # fmt: skip


def _error(path, line, problem):
    return InputFileError(path, problem, line=line)


class _Reader:
    """Parses a table block by block, carrying order checks across blocks."""

    def __init__(self, path, spec):
        self.path = Path(path)
        self.spec = spec
        self.names = [c.name for c in spec.columns]
        self.last = {}  # column -> last value seen, for order checks across blocks

    def check_header(self, line_no, text):
        fields = [f.strip() for f in text.lstrip("#").split(",")]
        expected = len(self.names)
        if len(fields) < expected:
            missing = self.names[len(fields):] if self.spec.header == "names" else []
            detail = f" (missing {', '.join(missing)})" if missing else ""
            raise _error(self.path, line_no, f"header has {len(fields)} columns, expected {expected}: "
                                             f"{','.join(self.names)}{detail}")  # fmt: skip
        if len(fields) > expected:
            raise _error(self.path, line_no, f"header has {len(fields)} columns, expected {expected}: "
                                             f"{','.join(self.names)}")  # fmt: skip
        if self.spec.header == "names" and fields != self.names:
            raise _error(self.path, line_no, f"header columns {','.join(fields)} differ from the expected "
                                             f"{','.join(self.names)}")  # fmt: skip

    def parse_block(self, numbers, texts, last_is_final_unterminated=False):
        """Parse rows (line numbers, texts) into a dict of column arrays."""
        cells = [t.split(",") for t in texts]
        width = len(self.names)
        for k, row in enumerate(cells):
            if len(row) != width:
                if last_is_final_unterminated and k == len(cells) - 1:
                    raise _error(self.path, numbers[k], f"truncated last line: {len(row)} of {width} fields")
                raise _error(self.path, numbers[k], f"expected {width} fields ({','.join(self.names)}), "
                                                    f"got {len(row)}")  # fmt: skip
        table = np.array(cells, dtype=str).reshape(len(cells), width)
        out = {"_line": np.asarray(numbers, dtype=np.int64)}  # file line of each row, for later checks
        for j, col in enumerate(self.spec.columns):
            out[col.name] = self._convert(table[:, j], col, numbers, last_is_final_unterminated)
        for name, mode in self.spec.order:
            self._check_order(out[name], name, mode, numbers)
        return out

    def _convert(self, strings, col, numbers, final_unterminated):
        if col.kind == "str":
            return np.char.strip(strings)
        dtype = np.int64 if col.kind == "int" else np.float64
        try:
            values = strings.astype(dtype)
        except (ValueError, OverflowError):
            values = None
        if values is None:
            parse = int if col.kind == "int" else float
            parsed = []
            for k, s in enumerate(strings):
                try:
                    parsed.append(parse(s.strip()))
                except (ValueError, OverflowError):
                    truncated = final_unterminated and k == len(strings) - 1
                    prefix = "truncated last line: " if truncated else ""
                    raise _error(self.path, numbers[k], f"{prefix}column '{col.name}' is not "
                                                        f"{'an integer' if col.kind == 'int' else 'a number'}: "
                                                        f"{s.strip()!r}") from None  # fmt: skip
            try:
                values = np.array(parsed, dtype=dtype)  # numpy rejected surrounding spaces that Python accepts
            except OverflowError:
                k = next(i for i, x in enumerate(parsed) if abs(x) > np.iinfo(np.int64).max)
                raise _error(self.path, numbers[k], f"column '{col.name}' does not fit in int64: {parsed[k]}") from None
        if col.kind == "float":
            bad = ~np.isfinite(values)
            if bad.any():
                k = int(np.argmax(bad))
                raise _error(self.path, numbers[k], f"column '{col.name}' is {values[k]} (NaN or infinite)")
        return values

    def _check_order(self, values, name, mode, numbers):
        if values.size == 0:
            return
        previous = np.concatenate(([self.last[name]], values[:-1])) if name in self.last else values[:-1]
        current = values if name in self.last else values[1:]
        offset = 0 if name in self.last else 1
        bad = current <= previous if mode == "strict" else current < previous
        if bad.any():
            k = int(np.argmax(bad))
            what = "repeats" if current[k] == previous[k] else "goes backwards from"
            raise _error(self.path, numbers[k + offset], f"column '{name}' {what} the previous row "
                                                         f"({current[k]} after {previous[k]})")  # fmt: skip
        self.last[name] = values[-1]


# Rows parsed at a time. Parsing goes through a fixed-width string array of all cells of a block (about 2.3 kB
# per row of a 7-column table, measured), so the block, not the file, bounds the transient memory of a read:
# 10,000 rows ~ 23 MB, whatever the file's length.
BLOCK_ROWS = 10_000


def iter_table(path, spec, block_rows=BLOCK_ROWS):
    """Yield dicts of column arrays, ``block_rows`` rows at a time, validating as described in the module doc."""
    path = Path(path)
    reader = _Reader(path, spec)
    with open_input(path, newline="") as handle:
        numbers, texts = [], []
        header_seen = False
        unterminated = False
        for line_no, raw in enumerate(handle, start=1):
            if not raw.endswith("\n"):
                unterminated = True
                if spec.require_newline:
                    raise _error(path, line_no, "truncated last line (the file does not end with a newline)")
            text = raw.strip()
            if not text:
                continue
            if not header_seen:
                header_seen = True
                if text.startswith("#"):
                    reader.check_header(line_no, text)
                    continue
                if spec.header != "optional":
                    raise _error(path, line_no, f"missing header line '#{','.join(reader.names)}'")
            numbers.append(line_no)
            texts.append(text)
            if len(texts) >= block_rows:
                yield reader.parse_block(numbers, texts)
                numbers, texts = [], []
        if not header_seen and spec.header != "optional":
            raise InputFileError(path, f"empty file: expected header '#{','.join(reader.names)}'")
        if texts:
            yield reader.parse_block(numbers, texts, last_is_final_unterminated=unterminated)


def read_table(path, spec, block_rows=BLOCK_ROWS):
    """Read a whole table into a dict of column arrays (see :func:`iter_table`), parsed ``block_rows`` at a
    time."""
    blocks = list(iter_table(path, spec, block_rows=block_rows))
    if not blocks:
        empty = {c.name: np.empty(0, dtype=_dtype(c.kind)) for c in spec.columns}
        return {"_line": np.empty(0, dtype=np.int64), **empty}
    return {name: np.concatenate([b[name] for b in blocks]) for name in blocks[0]}


def _dtype(kind):
    return {"int": np.int64, "str": str}.get(kind, np.float64)


def write_table(handle, names, arrays, formats):
    """Write a header and rows; ``formats`` is one printf format per column (``%d`` for int64 times)."""
    handle.write("#" + ",".join(names) + "\n")
    append_rows(handle, arrays, formats)


def append_rows(handle, arrays, formats):
    """Append rows (no header); NaN is written as ``nan``."""
    if len(arrays) == 0 or len(arrays[0]) == 0:
        return
    fmt = ",".join(formats)
    columns_ = [np.asarray(a) for a in arrays]
    rows = zip(*(c.tolist() for c in columns_))
    handle.write("".join((fmt % row) + "\n" for row in rows))
