"""``slamlens report`` writes one self-contained HTML page holding every figure (checked with html5lib's strict
HTML5 parser, each embedded PNG decoded, and the page opened in headless Chromium: no console error, every image
decoded and drawn); ``slamlens view --save`` writes a rerun recording without a display, which reads back with
the trajectories, the ellipsoids, the landmarks and the per-frame plots."""

import base64
import re

import cv2
import numpy as np
import pytest

from headless_browser import chromium, load_page
from slamlens.cli.main import main
from slamlens.io.landmarks import read_landmarks_csv
from slamlens.io.stream import Stream


@pytest.fixture(scope="module")
def runs(noisy_replay, tmp_path_factory):
    folder = tmp_path_factory.mktemp("report")
    out = []
    for estimator in ("msckf", "swf"):
        run = folder / estimator
        assert main(["run", str(noisy_replay), "--estimator", estimator, "--out", str(run), "--no-progress",
                     "--record-landmarks"]) == 0  # fmt: skip
        out.append(run)
    return out


def embedded_pngs(text):
    """{figure id: decoded BGR image} of a report page's embedded figures, in page order."""
    figures = re.findall(r'<figure id="(\w+)"><img src="data:image/png;base64,([A-Za-z0-9+/=]+)"', text)
    return {name: cv2.imdecode(np.frombuffer(base64.b64decode(data), np.uint8), cv2.IMREAD_COLOR)
            for name, data in figures}  # fmt: skip


def test_report_page_is_valid_html_and_holds_every_figure(runs, tmp_path, capsys):
    html5lib = pytest.importorskip("html5lib")
    page = tmp_path / "report.html"
    assert main(["report", *map(str, runs), "--out", str(page)]) == 0
    assert "figures: trajectories, error, nees, timing" in capsys.readouterr().out
    text = page.read_text()
    html5lib.HTMLParser(strict=True).parse(text)  # raises on any HTML5 parse error
    figures = embedded_pngs(text)
    assert list(figures) == ["trajectories", "error", "nees", "timing"]
    for name, image in figures.items():
        assert image is not None and image.shape[0] > 200 and image.std() > 5, name
    # Self-contained: nothing loaded from elsewhere; both runs in the table and their settings.
    assert not re.search(r'(src|href)="(?!data:)', text)
    assert text.count("<tr><td>msckf</td><td>msckf</td><td>ok</td>") == 1 and "<summary>swf (swf) settings" in text


needs_chromium = pytest.mark.skipif(chromium() is None, reason="chromium is not installed (make test installs it)")


@needs_chromium
def test_report_page_opens_in_headless_chromium_and_draws_every_figure(runs, tmp_path):
    page = tmp_path / "report.html"
    assert main(["report", *map(str, runs), "--out", str(page), "--title", "two runs"]) == 0
    pngs = embedded_pngs(page.read_text())
    load = load_page(page)
    assert load.errors == [] and load.title == "two runs"
    assert [image["figure"] for image in load.images] == list(pngs) == ["trajectories", "error", "nees", "timing"]
    for image in load.images:
        png = pngs[image["figure"]]
        assert image["decoded"] and (image["height"], image["width"]) == png.shape[:2], image
        # Drawn where the layout put it, at its own size (the page is wider than the figures): the screenshot's
        # pixels there are the figure's.
        x, y, w, h = (round(v) for v in image["box"])
        assert (h, w) == png.shape[:2], image
        drawn = load.screenshot[y:y + h, x:x + w].astype(float)
        assert drawn.shape[:2] == (h, w) and drawn.std() > 5
        assert np.abs(drawn - png).mean() < 3, image["figure"]
    below = load.screenshot[max(round(i["box"][1] + i["box"][3]) for i in load.images):]
    assert below.std() > 5  # the settings below the figures are drawn too


@needs_chromium
def test_headless_chromium_reports_broken_images_and_script_errors(tmp_path):
    """The check above can fail: a PNG that does not decode, a missing file and a script error are all seen."""
    good = base64.b64encode(cv2.imencode(".png", np.full((20, 30, 3), 128, np.uint8))[1].tobytes()).decode()
    page = tmp_path / "broken.html"
    page.write_text(f'<!DOCTYPE html><html><head><title>t</title></head><body>'
                    f'<figure id="good"><img src="data:image/png;base64,{good}" alt=""></figure>'
                    f'<figure id="bad"><img src="data:image/png;base64,{good[:40]}" alt=""></figure>'
                    f'<img src="missing.png" alt=""><script>console.error("boom"); notAFunction();</script>'
                    f"</body></html>")  # fmt: skip
    load = load_page(page)
    assert [(i["figure"], i["decoded"], i["width"]) for i in load.images] == [("good", True, 30), ("bad", False, 0),
                                                                             ("", False, 0)]  # fmt: skip
    assert any("ERR_FILE_NOT_FOUND" in e for e in load.errors)
    assert "console: boom" in load.errors and any("notAFunction is not defined" in e for e in load.errors)


def test_report_without_ground_truth_says_why(runs, tmp_path):
    from slamlens.eval.report_html import summarize_run

    bare = tmp_path / "bare"
    bare.mkdir()
    for name in ("run.json", "states.csv", "trajectory.txt", "timing.json"):
        (bare / name).write_bytes((runs[0] / name).read_bytes())
    text = (bare / "run.json").read_text()
    import json

    info = json.loads(text)
    info["groundtruth"] = None
    (bare / "run.json").write_text(json.dumps(info))
    summary = summarize_run(bare)
    assert summary.ate is None and summary.nees is None
    assert any("no ATE" in n for n in summary.notes) and any("no NEES" in n for n in summary.notes)


def test_recorded_landmarks_lie_on_the_true_ones(clean_replay, tmp_path):
    """Noise-free pixels, triangulated at their first stereo frame and placed with the estimated pose: at the
    simulation's true points up to the pose error (with 1 px noise the stereo depth alone errs by ~0.5 m at 5 m)."""
    run = tmp_path / "run"
    assert main(["run", str(clean_replay), "--estimator", "msckf", "--out", str(run), "--no-progress",
                 "--record-landmarks"]) == 0  # fmt: skip
    ids, points = read_landmarks_csv(run / "landmarks.csv")
    true_ids, true_points = Stream.open(clean_replay).landmarks
    lookup = dict(zip(true_ids.tolist(), true_points))
    errors = np.linalg.norm(points - np.array([lookup[i] for i in ids.tolist()]), axis=1)
    assert ids.size > 100 and np.median(errors) < 0.02 and errors.max() < 0.2


def test_view_save_writes_a_recording_that_reads_back(runs, tmp_path, capsys):
    rr = pytest.importorskip("rerun")
    recording = tmp_path / "runs.rrd"
    assert main(["view", *map(str, runs), "--save", str(recording)]) == 0
    assert recording.stat().st_size > 1000
    chunks = list(rr.chunk.RrdReader(recording).stream().collect().stream())
    rows = {}
    for chunk in chunks:
        rows[chunk.entity_path] = rows.get(chunk.entity_path, 0) + chunk.num_rows
    frames = len(np.loadtxt(runs[0] / "trajectory.txt"))
    for run in ("msckf", "swf"):
        assert rows[f"/world/{run}/trajectory"] == 1 and rows[f"/world/{run}/landmarks"] == 1
        assert rows[f"/world/{run}/pose"] == frames and rows[f"/world/{run}/covariance"] == frames
        assert rows[f"/plots/{run}/ate_m"] > frames // 2 and rows[f"/plots/{run}/ms_per_frame"] == frames
        assert rows[f"/plots/{run}/nees_position"] > frames // 2
    assert rows["/world/groundtruth"] == 1


def _rows_per_entity(rr, recording):
    rows = {}
    for chunk in rr.chunk.RrdReader(recording).stream().collect().stream():
        rows[chunk.entity_path] = rows.get(chunk.entity_path, 0) + chunk.num_rows
    return rows


def test_run_view_save_streams_one_live_pose_per_processed_frame(noisy_replay, tmp_path, monkeypatch):
    """``run --save`` logs each frame from the runner's per-frame hook: the live poses are the run's states (the
    causal estimate, as written to states.csv), one per processed frame, then the finished run's full view."""
    rr = pytest.importorskip("rerun")
    from slamlens.eval import viewer

    seen = []
    log_pose = viewer.log_pose
    monkeypatch.setattr(viewer, "log_pose",
                        lambda rec, name, p, *a: (seen.append((name, p)), log_pose(rec, name, p, *a)))  # fmt: skip
    run, recording = tmp_path / "msckf", tmp_path / "live.rrd"
    assert main(["run", str(noisy_replay), "--estimator", "msckf", "--out", str(run), "--no-progress",
                 "--max-frames", "30", "--save", str(recording)]) == 0  # fmt: skip
    rows = _rows_per_entity(rr, recording)
    states = np.loadtxt(run / "trajectory.txt")
    assert len(states) == 30
    assert rows["/live/msckf/pose"] == 30 and rows["/live/msckf/covariance"] == 30
    assert rows["/plots/msckf/backend_ms"] == 30
    live = np.array([p for name, p in seen if name == "live/msckf"])
    np.testing.assert_allclose(live, states[:, 1:4], atol=1e-6)  # trajectory.txt holds the same causal estimate
    # The finished run is appended: aligned trajectory, ground truth, its per-frame pose and plots.
    assert rows["/world/msckf/trajectory"] == 1 and rows["/world/groundtruth"] == 1 and rows["/world/msckf/pose"] == 30


def test_run_view_without_a_display_records_beside_the_run(noisy_replay, tmp_path, monkeypatch, capsys):
    rr = pytest.importorskip("rerun")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    run = tmp_path / "swf"
    assert main(["run", str(noisy_replay), "--estimator", "swf", "--out", str(run), "--no-progress",
                 "--max-frames", "12", "--view"]) == 0  # fmt: skip
    assert f"no display: the view is recorded in {tmp_path / 'swf.rrd'}" in capsys.readouterr().err
    assert _rows_per_entity(rr, tmp_path / "swf.rrd")["/live/swf/pose"] == 12


def test_run_save_needs_an_rrd_name(noisy_replay, tmp_path, capsys):
    assert main(["run", str(noisy_replay), "--estimator", "msckf", "--out", str(tmp_path / "r"), "--no-progress",
                 "--save", str(tmp_path / "live.txt")]) != 0  # fmt: skip
    assert "expected a rerun recording file name ending in .rrd" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


def test_a_legend_of_many_runs_names_the_first_and_counts_the_rest():
    from matplotlib.figure import Figure

    from slamlens.eval.report_figures import BAND, GROUND_TRUTH, LEGEND_RUNS, legend

    ax = Figure().subplots()
    ax.plot([0, 1], [0, 1], label=GROUND_TRUTH)
    for k in range(LEGEND_RUNS + 4):
        ax.plot([0, 1], [k, k], label=f"run {k}")
    ax.axhspan(0, 1, label=BAND)
    legend(ax, "best")
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert texts == [GROUND_TRUTH, BAND, *[f"run {k}" for k in range(LEGEND_RUNS)],
                     "and 4 more runs (the table lists all)"]  # fmt: skip
    empty = Figure().subplots()
    legend(empty, "best")  # nothing plotted: an empty legend, no error
    assert empty.get_legend().get_texts() == []
