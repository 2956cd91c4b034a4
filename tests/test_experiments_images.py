"""``slamlens reproduce table3 --vision images``: a short rendered flight through the stereo front end, its left
camera fed to P2's four monocular rows; the rendered flight is table1's (one cache entry for both tables); GTSAM's
row starts the way the presets do, without the ground truth; options that do not go together are refused."""

import json
import shutil

import numpy as np
import pytest

from slamlens.cli.main import main
from slamlens.experiments import table1, table3
from slamlens.experiments.execution import RUNS_DIR, STREAMS_DIR
from slamlens.experiments.options import Options
from slamlens.io.run_output import read_run_output
from slamlens.io.stream import Stream

# Take-off of V1_02 and 2 s of its flight: 4.5 s of rendered images (90 stereo frames).
SHORT = {"quick": True, "jobs": 1, "backend": "serial", "progress": False, "duration": 2.0, "sequences": ["V1_02"],
         "vision": "images"}  # fmt: skip
GROUNDTRUTH_FILES = ("groundtruth.txt", "groundtruth_states.csv", "groundtruth_positions.csv", "initial_state.yaml")


@pytest.fixture(scope="module")
def images_table(tmp_path_factory, data_dir):
    out = tmp_path_factory.mktemp("table3_images")
    options = Options(out=out, **SHORT)
    table3.reproduce(options)
    return out, options


def _rows(out):
    lines = [line for line in (out / "table3.csv").read_text().splitlines() if not line.startswith("#")]
    return [line.split(",") for line in lines[1:]]


def _spec(run_dir):
    return json.loads((run_dir / "spec.json").read_text())


def test_every_row_runs_on_the_left_camera_of_the_rendered_flight(images_table):
    out, _ = images_table
    rows = _rows(out)
    assert [r[0] for r in rows] == [e.label for e in table3.ESTIMATORS]
    for row in rows:
        assert row[1] == "1/1" and np.isfinite(float(row[2])) and float(row[2]) < 0.2, row
    md = (out / "table3.md").read_text()
    assert "rendered images, klt front end, left camera" in md and "LEFT camera only" in md
    assert "max_frames_without_landmarks=100" in md and "1 run (rendering) per sequence" in md
    # The four rows ran on one stream: one camera, the stereo stream's left pixels up to the flight's end.
    inputs = {_spec(p.parent)["input"] for p in (out / RUNS_DIR).glob("*/*/*/spec.json")}
    assert len(inputs) == 1
    mono = Stream.open(inputs.pop())
    stereo = Stream.open(mono.meta["left_camera_of"])
    assert mono.num_cameras == 1 and stereo.num_cameras == 2 and mono.initial_state is None
    left = sum(int(f.seen[:, 0].sum()) for f in stereo if f.t_ns <= mono.meta["end_ns"])
    assert int(mono.header["observations"]) == left > 0
    assert sum(int(f.seen[:, 1].sum()) for f in stereo) > 0  # the stereo stream had right pixels to drop


def test_the_rendered_flight_is_the_one_table1_runs_on(images_table):
    """table1 and table3 reproduced into one --out share the rendered stream: the same spec, the same folder."""
    out, options = images_table
    [rendered] = (out / STREAMS_DIR / "euroc-render").glob("*/*/spec.json")
    table1_specs = [spec for _, _, spec in table1._streams(options, options.sizes(table1.FULL, table1.QUICK))]
    assert [s.to_dict() for s in table1_specs] == [json.loads(rendered.read_text())]


def test_gtsam_row_starts_like_the_presets_without_the_ground_truth(images_table, tmp_path):
    """Inc. FLS started by static initialization on the stand-still (no initial_state.yaml); run again on a copy
    of its stream without any ground truth, it gives the same trajectory."""
    from slamlens.peers import run_peer

    out, _ = images_table
    [run_dir] = [p.parent for p in (out / RUNS_DIR / "gtsam-inc-fls").glob("*/*/run.json")]
    run = read_run_output(run_dir)
    assert run.info["settings"]["prior_source"].startswith("static initialization")
    spec = _spec(run_dir)
    blind = tmp_path / "no_truth"
    shutil.copytree(spec["input"], blind)
    for name in GROUNDTRUTH_FILES:
        (blind / name).unlink(missing_ok=True)
    settings = {k: v for k, v in spec["settings"].items() if k != "label"}
    result = run_peer("gtsam-inc-fls", blind, tmp_path / "run", settings)
    assert result.ok, result.message
    again = read_run_output(tmp_path / "run")
    assert again.groundtruth is None and again.info["settings"]["prior_source"] == run.info["settings"]["prior_source"]
    np.testing.assert_allclose(again.trajectory.p, run.trajectory.p, atol=1e-9)


def test_a_left_camera_copy_needs_a_stereo_stream(images_table, tmp_path):
    from slamlens.io.left_camera import write_left_camera_copy

    out, _ = images_table
    [mono] = (out / STREAMS_DIR / "left-camera").glob("*/*/stream.yaml")
    with pytest.raises(ValueError, match="a left-camera copy needs a stereo stream, this one has 1 camera"):
        write_left_camera_copy(mono.parent, tmp_path / "copy")


@pytest.mark.parametrize("words, message", [
    (["table3", "--vision", "images", "--landmarks", "20"], "with --vision images the front end finds its own"),
    (["table3", "--tracker", "brisk"], "--tracker picks the front end of --vision images"),
    (["table2", "--vision", "images"], "--vision images is implemented for table1, fig1, table3 only, not for table2"),
    (["all", "--vision", "images"], "not for table2"),
])  # fmt: skip
def test_options_that_do_not_go_together_are_refused(words, message, tmp_path, capsys):
    assert main(["reproduce", *words, "--out", str(tmp_path / "out"), "--no-progress"]) == 1
    assert message in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
