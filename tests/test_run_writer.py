"""The streaming run-folder writer: the folder it writes frame by frame is the one write_run_output writes from
whole arrays (same files, same text, same arrays); failed runs keep their frames; interruptions leave no file."""

import numpy as np
import pytest

from slamlens.estimators import runner
from slamlens.io.run_output import HEALTH_FILE, CovarianceSeries, RunInfo, read_run_output, write_run_output
from slamlens.io.run_writer import RunFolderWriter
from slamlens.io.states import NavStates, read_states_csv
from slamlens.io.stream import Stream

TEXT_FILES = ("states.csv", "trajectory.txt", "timing.json", "run.json")


class _Recording(RunFolderWriter):
    """The streaming writer, also keeping what it was given, to write the same run the whole-array way."""

    def __init__(self, *args):
        super().__init__(*args)
        self.t_ns, self.states, self.covariances = [], [], []
        self.finished = None

    def append(self, t_ns, state, covariance):
        super().append(t_ns, state, covariance)
        self.t_ns.append(t_ns)
        self.states.append(np.array(state))
        self.covariances.append(np.array(covariance))

    def replace_states(self, states):
        super().replace_states(states)
        self.states = [np.array(s) for s in states]

    def finish(self, info, timing=None, groundtruth=None):
        super().finish(info, timing, groundtruth)
        self.finished = (info, timing)


def _whole_array_folder(rec, folder, groundtruth):
    """What run_stream wrote before it streamed: every frame kept, then one write_run_output."""
    info, timing = rec.finished
    states = covariance = None
    if rec.states:
        a, t = np.array(rec.states), np.array(rec.t_ns, dtype=np.int64)
        states = NavStates(t, a[:, 0:3], a[:, 3:7], a[:, 7:10], a[:, 10:13], a[:, 13:16])
        covariance = CovarianceSeries(t, np.array(rec.covariances), rec.chart)
    write_run_output(folder, info, states, covariance, timing, groundtruth)


def _run_recorded(monkeypatch, stream_dir, out_dir, preset, overrides=(), max_frames=12):
    made = []
    monkeypatch.setattr(runner, "RunFolderWriter", lambda *a: made.append(_Recording(*a)) or made[-1])
    result = runner.run_stream(stream_dir, out_dir, preset, overrides, progress=False, max_frames=max_frames)
    return result, made[0]


def _assert_same_folder(new, old):
    """The same folder, but for health.csv, which run_stream writes beside what write_run_output writes."""
    names = sorted(p.name for p in new.iterdir() if p.name != HEALTH_FILE)
    assert (new / HEALTH_FILE).is_file()
    assert names == sorted(p.name for p in old.iterdir())
    assert not [n for n in names if n.endswith(".tmp")]
    for name in TEXT_FILES:
        assert (new / name).read_bytes() == (old / name).read_bytes(), name
    a, b = np.load(new / "covariance.npz"), np.load(old / "covariance.npz")
    assert a.files == b.files == ["covariance", "t"]
    for key in a.files:
        assert a[key].dtype == b[key].dtype and a[key].shape == b[key].shape
        np.testing.assert_array_equal(a[key], b[key])


@pytest.mark.parametrize("preset", ["fls", "batch"])  # batch rewrites its states with the smoothed ones at the end
def test_streamed_folder_equals_whole_array_folder(monkeypatch, clean_replay, tmp_path, preset):
    result, rec = _run_recorded(monkeypatch, clean_replay, tmp_path / "new", preset)
    assert not result.failure and result.frames == 12
    stream = Stream.open(clean_replay)
    _whole_array_folder(rec, tmp_path / "old", stream.groundtruth_states)
    _assert_same_folder(tmp_path / "new", tmp_path / "old")
    # The ground truth is copied as is rather than parsed and rewritten: the same states either way (the reader
    # renormalizes quaternions, which may move the 15th significant digit of a rewrite).
    assert (tmp_path / "new" / "groundtruth_states.csv").read_bytes() == stream.groundtruth_states_file.read_bytes()
    new_gt, old_gt = (read_states_csv(tmp_path / d / "groundtruth_states.csv") for d in ("new", "old"))
    for name in ("t_ns", "p", "q_wxyz", "v", "b_g", "b_a"):
        np.testing.assert_allclose(getattr(new_gt, name), getattr(old_gt, name), rtol=1e-14, atol=1e-15)


def test_failed_run_keeps_its_frames(monkeypatch, clean_replay, tmp_path):
    """An estimator failure mid-stream: the frames before it are written, run.json says failed."""
    engine_class = runner._core.estimators.Engine

    class FailingAtFrame5:
        def __init__(self, settings):
            self.engine, self.frames = engine_class(settings), 0
            self.settings = self.engine.settings

        def initialize(self, *args):
            self.frames = 1
            return self.engine.initialize(*args)

        def process_frame(self, *args):
            if self.frames == 5:
                raise runner.EstimatorFailure("diverged at frame 5")
            self.frames += 1
            return self.engine.process_frame(*args)

    monkeypatch.setattr(runner._core.estimators, "Engine", FailingAtFrame5)
    result, rec = _run_recorded(monkeypatch, clean_replay, tmp_path / "new", "fls")
    assert result.failure == "diverged at frame 5" and result.frames == 5
    out = read_run_output(tmp_path / "new")
    assert out.info["status"] == "failed" and out.info["message"] == "diverged at frame 5"
    assert len(out.states) == 5 and out.covariance.covariance.shape == (5, 15, 15)
    _whole_array_folder(rec, tmp_path / "old", Stream.open(clean_replay).groundtruth_states)
    _assert_same_folder(tmp_path / "new", tmp_path / "old")


def _frame(k):
    q = np.array([1.0, 0.0, 0.0, 0.0])
    return 10**9 + k * 50_000_000, np.concatenate([[k, 0.0, 1.0], q, np.zeros(9)]), np.eye(15) * (1 + k)


def test_interruption_leaves_no_file(tmp_path):
    """An interrupt before finish(): no temporary file, no new output, an earlier complete run left as it was."""
    folder = tmp_path / "run"
    with RunFolderWriter(folder, "fls", "traditional_global") as w:
        w.append(*_frame(0))
        w.finish(RunInfo(estimator="fls"))
    before = {p.name: p.read_bytes() for p in folder.iterdir()}
    with pytest.raises(KeyboardInterrupt):
        with RunFolderWriter(folder, "ekf", "traditional_global") as w:
            for k in range(3):
                w.append(*_frame(k))
            raise KeyboardInterrupt
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == before
    assert len(read_run_output(folder).states) == 1


def test_bad_frame_raises_and_cleans_up(tmp_path):
    folder = tmp_path / "run"
    with pytest.raises(ValueError, match=r"covariance.npz \(frame 1\).*NaN"):
        with RunFolderWriter(folder, "fls", "traditional_global") as w:
            w.append(*_frame(0))
            t, state, cov = _frame(1)
            cov[3, 3] = np.nan
            w.append(t, state, cov)
    with pytest.raises(ValueError, match="timestamps do not increase at index 1"):
        with RunFolderWriter(folder, "fls", "traditional_global") as w:
            w.append(*_frame(0))
            w.append(*_frame(0))
    assert not folder.exists() and not list(tmp_path.iterdir())


def test_failed_run_without_frames(tmp_path):
    with RunFolderWriter(tmp_path / "run", "fls", "traditional_global") as w:
        with pytest.raises(ValueError, match="must have states"):
            w.finish(RunInfo(estimator="fls"))
        w.finish(RunInfo(estimator="fls", status="failed", message="no start"))
    out = read_run_output(tmp_path / "run")
    assert out.states is None and out.covariance is None and out.info["covariance_chart"] is None
    assert sorted(p.name for p in (tmp_path / "run").iterdir()) == ["run.json", "timing.json"]
