"""``slamlens reproduce``: each experiment in a tiny quick form writes its tables (rows, columns, finite numbers)
and figures, each row linking the ``slamlens report`` page of its runs; a second invocation reruns nothing; the
CLI records its command; Dask's local cluster runs it too."""

import csv
import json
import math
import re

import pytest

from slamlens.cli.main import main
from slamlens.experiments import table1, table2, table3
from slamlens.experiments.execution import RUNS_DIR, STREAMS_DIR
from slamlens.experiments.options import Options
from slamlens.experiments.runner import DONE_FILE
from slamlens.version import git_commit

# Tiny sizes: a few seconds of stream and a few landmarks per frame, so the whole file takes ~30 s on one core.
TINY = {"quick": True, "jobs": 1, "backend": "serial", "progress": False, "duration": 2.0, "landmarks": 20}


def read_csv(path):
    rows = [line for line in path.read_text().splitlines() if not line.startswith("#")]
    reader = list(csv.reader(rows))
    return reader[0], reader[1:]


def finite(text):
    return text != "" and math.isfinite(float(text))


def done_markers(out):
    return {p: p.stat().st_mtime_ns for p in sorted(out.glob(f"**/{DONE_FILE}"))}


def linked_pages(out, cell, text=r"report"):
    """The report pages a table cell links to (Markdown links relative to the table's folder), read."""
    links = re.findall(rf"\[({text})\]\((reports/[^)]+\.html)\)", cell)
    assert links and " ".join(f"[{t}]({p})" for t, p in links) == cell, cell
    return [(out / p).read_text() for _, p in links]


def page_runs(page):
    """(estimator, status, ATE RMSE [m]) of each run in a report page's table."""
    return [(e, s, float(a)) for e, s, a in re.findall(r"<tr><td>seed[^<]*</td><td>([^<]+)</td><td>(\w+)</td>"
                                                       r"<td>\d+</td><td>([^<]+)</td>", page)]  # fmt: skip


def test_table1_quick(tmp_path, data_dir):
    written = table1.reproduce(Options(out=tmp_path, sequences=["V1_01"], **TINY))
    assert {p.name for p in written} == {"table1.md", "table1.csv", "table1_layout.md", "table1_layout.csv", "fig1.png"}
    header, rows = read_csv(tmp_path / "table1.csv")
    assert header == ["sequence", "imu", "estimator", "runs ok", "translation_m", "translation_m (paper)",
                      "rotation_deg", "rotation_deg (paper)", "report"]  # fmt: skip
    # Nine estimators on V1_01 with the synthetic IMU and again with its real IMU.
    assert [(r[0], r[1], r[2]) for r in rows] == [("V1_01", imu, e.label) for imu in ("synthetic", "real")
                                                  for e in table1.ESTIMATORS]  # fmt: skip
    for row, entry in zip(rows, 2 * table1.ESTIMATORS):
        assert row[3] == "1/1" and all(finite(row[k]) for k in (4, 5, 6, 7)), row
        # The row's report page shows its one run: the row's estimator, and its ATE (both se3-aligned).
        [page] = linked_pages(tmp_path, row[8])
        [(estimator, status, ate)] = page_runs(page)
        assert estimator == entry.estimator and status == "ok"
        assert ate == pytest.approx(float(row[4]), rel=1e-3)
    assert len({row[8] for row in rows}) == len(rows)  # a page per row
    md = (tmp_path / "table1.md").read_text()
    assert "QUICK" in md and "seeds: 0" in md
    made_here = f"git {git_commit()}" if git_commit() else "an unrecorded commit"
    assert f"runs made at {made_here} ({len(rows)})" in md  # every run was made now, by this code
    _, layout = read_csv(tmp_path / "table1_layout.csv")
    assert [r[0] for r in layout] == ["V1_01 (synthetic IMU)", "V1_01 (real IMU)"] and "(paper 0.09 m" in layout[0][1]
    assert layout[0][1].endswith(f") {rows[0][8]}")  # the paper's layout links the same pages


def test_table2_quick_and_resume(tmp_path, data_dir):
    options = Options(out=tmp_path, runs=2, **{**TINY, "duration": 3.0})
    written = table2.reproduce(options)
    assert {p.name for p in written} == {"table2.md", "table2.csv", "fig2.png", "fig3.png", "fig4.png"}
    header, rows = read_csv(tmp_path / "table2.csv")
    assert header[:4] == ["estimator", "successful runs", "position", "position (paper)"]
    assert [r[0] for r in rows] == ["Reference", *[e.label for e in table2.ESTIMATORS]]
    by_label = {r[0]: r for r in rows}
    assert by_label["Reference"][2:8] == ["3", "3", "3", "3", "6", "6"]
    for entry in table2.ESTIMATORS:
        row = by_label[entry.label]
        assert row[1] == "2/2", row
        assert all(finite(row[header.index(c)]) for c in ("position", "orientation", "pose", "rmse position [m]"))
    assert by_label["iSAM2"][header.index("pose (paper)")] == "9.3"
    # Each estimator's row links one report page of its two runs; the reference row has none.
    assert by_label["Reference"][header.index("report")] == ""
    for entry in table2.ESTIMATORS:
        [page] = linked_pages(tmp_path, by_label[entry.label][header.index("report")])
        assert [(e, s) for e, s, _ in page_runs(page)] == [(entry.estimator, "ok")] * 2, entry.label
    markers = done_markers(tmp_path)
    assert len(markers) == 2 + 2 * len(table2.ESTIMATORS)  # two streams, every estimator on each
    table2.reproduce(options)  # resumes: every stream and run cached, nothing written again
    assert done_markers(tmp_path) == markers


def test_table3_quick_resumes_only_missing_runs(tmp_path, data_dir):
    options = Options(out=tmp_path, sequences=["V1_02"], **TINY)
    table3.reproduce(options)
    header, rows = read_csv(tmp_path / "table3.csv")
    assert header == ["estimator", "successful runs", "V1_02", "V1_02 (paper)", "report"]
    assert [r[0] for r in rows] == [e.label for e in table3.ESTIMATORS]
    assert all(r[1] == "1/1" and finite(r[2]) for r in rows), rows
    assert [r[3] for r in rows] == ["0.28", "0.28", "0.39", ""]
    for row, entry in zip(rows, table3.ESTIMATORS):  # one page per sequence, the link named by it
        [page] = linked_pages(tmp_path, row[4], text="V1_02")
        assert [e for e, _, _ in page_runs(page)] == [entry.estimator]
    markers = done_markers(tmp_path)
    assert len(markers) == 1 + 4
    # An interrupted reproduction: one run lost its marker; only that run is run again, with the same result.
    lost = next(p for p in markers if RUNS_DIR in p.parts and "ri-fls" in p.parts)
    before = json.loads(lost.read_text())["result"]
    lost.unlink()
    table3.reproduce(options)
    after = done_markers(tmp_path)
    assert after.keys() == markers.keys()
    assert [p for p in after if after[p] != markers.get(p)] == [lost]
    assert json.loads(lost.read_text())["result"] == before
    assert read_csv(tmp_path / "table3.csv")[1] == rows
    assert all(STREAMS_DIR in p.parts or RUNS_DIR in p.parts for p in after)


def test_cli_reproduce_records_command(tmp_path, data_dir, capsys):
    out = tmp_path / "out"
    code = main(["reproduce", "table3", "--out", str(out), "--quick", "--jobs", "1", "--duration", "2",
                 "--landmarks", "20", "--sequences", "V1_02", "--no-progress"])  # fmt: skip
    assert code == 0
    assert str(out / "table3.md") in capsys.readouterr().out
    md = (out / "table3.md").read_text()
    assert (f"`slamlens reproduce table3 --out {out} --jobs 1 --duration 2.0 --landmarks 20 --sequences V1_02 "
            "--quick`") in md  # fmt: skip
    assert main(["reproduce", "table3", "--out", str(out), "--runs", "0"]) == 1
    assert main(["reproduce", "table3", "--out", str(out), "--quick", "--sequences", "V9_99"]) == 1
    assert "no ground truth for sequence(s) V9_99" in capsys.readouterr().err


def test_dask_backend(tmp_path, data_dir):
    pytest.importorskip("dask.distributed")
    options = Options(out=tmp_path, sequences=["V1_02"], **{**TINY, "backend": "dask", "jobs": 2})
    table3.reproduce(options)
    _, rows = read_csv(tmp_path / "table3.csv")
    assert all(r[1] == "1/1" and finite(r[2]) for r in rows), rows
