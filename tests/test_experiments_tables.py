"""Tables writer: published numbers beside ours, provenance recorded, Markdown and CSV written."""

import csv

import pytest

from slamlens.datasets.paths import shared_data_dir
from slamlens.experiments.tables import Table, provenance, read_published, with_published, write_table
from slamlens.io.errors import InputFileError


@pytest.fixture
def published_dir(tmp_path):
    (tmp_path / "toy.csv").write_text("# Toy table: ATE [m].\nsequence,estimator,translation_m\n"
                                      "V1_01,EKF,1.10\nV1_02,EKF,\n")  # fmt: skip
    return tmp_path


def test_published_beside_ours(published_dir):
    paper = read_published("toy", published_dir)
    assert paper.header == ["sequence", "estimator", "translation_m"]
    assert paper.rows == [["V1_01", "EKF", 1.10], ["V1_02", "EKF", None]]
    ours = Table(["sequence", "estimator", "translation_m", "runs"],
                 [["V1_01", "EKF", 0.93, 3], ["MH_01", "EKF", 0.5, 3]])
    merged = with_published(ours, paper, keys=["sequence", "estimator"])
    assert merged.header == ["sequence", "estimator", "translation_m", "translation_m (paper)", "runs"]
    assert merged.rows == [["V1_01", "EKF", 0.93, 1.10, 3], ["MH_01", "EKF", 0.5, None, 3]]
    assert merged.notes == ["paper: Toy table: ATE [m]."]


def test_bad_published_row_is_named(tmp_path):
    (tmp_path / "bad.csv").write_text("a,b\n1,2\n1,2,3\n")
    with pytest.raises(InputFileError, match=r"bad\.csv:3: expected 2 columns"):
        read_published("bad", tmp_path)


def test_write_table_records_command_version_and_seeds(tmp_path, published_dir):
    merged = with_published(Table(["sequence", "estimator", "translation_m"], [["V1_01", "EKF", 0.93]]),
                            read_published("toy", published_dir), ["sequence", "estimator"])  # fmt: skip
    made_by = provenance(seeds=range(100), command="slamlens reproduce table1 --out results")
    md, csv_path = write_table(tmp_path, "table1", "P1 Table I", merged, made_by)
    text = md.read_text()
    assert "| V1_01 | EKF | 0.93 | 1.1 |" in text
    assert "`slamlens reproduce table1 --out results`" in text and "seeds: 0-99" in text and "slamlens 0.1.0" in text
    lines = csv_path.read_text().splitlines()
    assert lines[0] == "# P1 Table I" and "# command: slamlens reproduce table1 --out results" in lines
    rows = list(csv.reader(line for line in lines if not line.startswith("#")))
    assert rows[0] == ["sequence", "estimator", "translation_m", "translation_m (paper)"]
    assert rows[1:] == [["V1_01", "EKF", "0.93", "1.1"]]


def test_table_names_the_commits_of_its_cached_runs(tmp_path):
    made_by = provenance(seeds=[0, 1, 2], command="slamlens reproduce table2 --out r",
                         run_commits=["bafae49", "a76ea49", "a76ea49", None])  # fmt: skip
    md, csv_path = write_table(tmp_path, "table2", "P2 Table 2", Table(["estimator"], [["RI-FLS"]]), made_by)
    expected = "runs made at git a76ea49 (2), git bafae49 (1), an unrecorded commit (1)"
    assert expected in md.read_text() and f"# {expected}" in csv_path.read_text().splitlines()


def test_reads_the_shared_published_tables():
    if shared_data_dir(required=False) is None:
        pytest.skip("shared data not available")
    table1 = read_published("p1_table1_ate")
    row = next(r for r in table1.rows if r[:2] == ["V1_01", "EKF"])
    assert row[2:] == [1.10, 8.79]  # P1 Table I: EKF on V1_01, 1.10 m, 8.79 deg
    nees = read_published("p2_table2_nees")
    assert nees.rows[-1] == ["RI-FLS", 3.3, 3.4, 6.6]
