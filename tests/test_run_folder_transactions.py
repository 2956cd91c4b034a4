"""Run folders are transactions: one writer per folder, a new run replaces the old one only when complete, a
failure or a kill leaves the previous run intact, stale partial folders are removed, Ctrl-C / SIGTERM end a run
marked interrupted with exit 130 / 143, and a killed reproduction's workers die with it."""

import errno
import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from slamlens.io.run_folder import RunFolderBusy, RunFolderTransaction
from slamlens.io.run_output import RUN_FILES, RunInfo, read_run_output
from slamlens.io.run_writer import RunFolderWriter


def _frame(k):
    q = np.array([1.0, 0.0, 0.0, 0.0])
    return 10**9 + k * 50_000_000, np.concatenate([[k, 0.0, 1.0], q, np.zeros(9)]), np.eye(15) * (1 + k)


def _write_run(folder, estimator, frames):
    with RunFolderWriter(folder, estimator, "traditional_global") as w:
        for k in range(frames):
            w.append(*_frame(k))
        w.finish(RunInfo(estimator=estimator))


def _snapshot(folder):
    return {p.name: p.read_bytes() for p in folder.iterdir()}


def _hidden_siblings(folder):
    return sorted(p.name for p in folder.parent.iterdir() if p.name.startswith("."))


def test_second_writer_is_refused_and_the_first_one_finishes(tmp_path):
    folder = tmp_path / "run"
    with RunFolderWriter(folder, "fls", "traditional_global") as first:
        first.append(*_frame(0))
        with pytest.raises(RunFolderBusy, match=rf"pid {os.getpid()}.*writing this run folder.*--out"):
            RunFolderWriter(folder, "ekf", "traditional_global")
        first.finish(RunInfo(estimator="fls"))
    assert read_run_output(folder).info["estimator"] == "fls"
    assert _hidden_siblings(folder) == []  # lock and partial folder gone
    _write_run(folder, "ekf", 2)  # the lock is free again
    assert read_run_output(folder).info["estimator"] == "ekf"


def test_run_folder_has_the_permissions_mkdir_gives(tmp_path):
    from slamlens.io.atomic import current_umask

    _write_run(tmp_path / "run", "fls", 1)
    os.mkdir(tmp_path / "plain")
    assert (tmp_path / "run").stat().st_mode & 0o777 == (tmp_path / "plain").stat().st_mode & 0o777
    assert (tmp_path / "run").stat().st_mode & 0o777 == 0o777 & ~current_umask()


def test_a_second_process_is_refused(tmp_path):
    folder = tmp_path / "run"
    with RunFolderTransaction(folder, RUN_FILES):
        code = f"from slamlens.io.run_output import RunInfo, write_run_output\n" \
               f"write_run_output({str(folder)!r}, RunInfo(estimator='x', status='failed'))"  # fmt: skip
        proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode != 0 and "another slamlens process" in proc.stderr
    assert not folder.exists()


def test_disk_full_keeps_the_previous_run_and_names_the_folder(tmp_path, monkeypatch):
    folder = tmp_path / "run"
    _write_run(folder, "fls", 3)
    before = _snapshot(folder)

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", "covariance.npz")

    with RunFolderWriter(folder, "ekf", "traditional_global") as w:
        w.append(*_frame(0))
        monkeypatch.setattr(w, "_write_covariance_npz", full)
        with pytest.raises(OSError, match=rf"writing the run folder {folder} failed: No space left on device.*"
                                          "previous run there is kept") as info:  # fmt: skip
            with w:
                w.finish(RunInfo(estimator="ekf"))
    assert info.value.errno == errno.ENOSPC
    assert _snapshot(folder) == before and _hidden_siblings(folder) == []


def test_stale_partial_and_previous_folders_are_cleaned(tmp_path):
    folder = tmp_path / "run"
    _write_run(folder, "fls", 2)
    (tmp_path / "run" / "spec.json").write_text("{}")  # not a run file: carried over to the next run
    (tmp_path / "run" / ".states.csv.abc.tmp").write_text("left by a kill")
    partial = tmp_path / ".run.partial-dead"
    partial.mkdir()
    (partial / "states.csv").write_text("half")
    _write_run(folder, "ekf", 4)
    assert _hidden_siblings(folder) == []
    assert read_run_output(folder).info["estimator"] == "ekf" and (folder / "spec.json").read_text() == "{}"
    assert not (folder / ".states.csv.abc.tmp").exists()


def test_a_kill_between_the_renames_puts_the_previous_run_back(tmp_path):
    """A writer killed after it renamed the old run aside and before it renamed the new one in."""
    folder = tmp_path / "run"
    _write_run(folder, "fls", 2)
    os.rename(folder, tmp_path / ".run.previous-12345")
    with RunFolderTransaction(folder, RUN_FILES):
        assert read_run_output(folder).info["estimator"] == "fls"


def test_interrupted_writer_leaves_the_previous_run(tmp_path):
    folder = tmp_path / "run"
    _write_run(folder, "fls", 1)
    before = _snapshot(folder)
    with pytest.raises(KeyboardInterrupt):
        with RunFolderWriter(folder, "ekf", "traditional_global") as w:
            w.append(*_frame(0))
            raise KeyboardInterrupt
    assert _snapshot(folder) == before and _hidden_siblings(folder) == []


def _wait_for(predicate, timeout=60.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.05)
    return False


def _partial_with_frames(parent, name, frames):
    def check():
        for partial in parent.glob(f".{name}.partial-*"):
            states = partial / "states.csv"
            if states.is_file() and states.stat().st_size > 0 and len(states.read_text().splitlines()) > frames:
                return True
        return False

    return check


@pytest.fixture(scope="module")
def long_stream(tmp_path_factory):
    from estimator_streams import replay_stream

    return replay_stream(tmp_path_factory.mktemp("long") / "stream", seed=1, duration=20.0, landmarks=40)


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_ends_run_marked_interrupted(long_stream, tmp_path, sig, code):
    out = tmp_path / "run"
    # An ignored SIGINT is inherited and Python then keeps it ignored; in the whole suite this test's child
    # inherited it so (which earlier test leaves it is not known): the run starts with the default, as in a terminal.
    proc = subprocess.Popen([sys.executable, "-m", "slamlens.cli.main", "run", str(long_stream), "--estimator",
                             "fls", "--out", str(out), "--no-progress"], stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))  # fmt: skip
    try:
        assert _wait_for(_partial_with_frames(tmp_path, "run", 5)), "the run did not start writing"
        proc.send_signal(sig)
        _, stderr = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == code, stderr
    assert ("SIGTERM" if sig == signal.SIGTERM else "Ctrl-C") in stderr and "stopped" in stderr
    run = read_run_output(out)
    assert run.info["status"] == "interrupted" and "after" in run.info["message"]
    assert 5 <= len(run.states) < 400
    assert _hidden_siblings(out) == []


def test_kill_during_run_keeps_previous_run(long_stream, tmp_path):
    out = tmp_path / "run"
    _write_run(out, "fls", 3)
    before = _snapshot(out)
    proc = subprocess.Popen([sys.executable, "-m", "slamlens.cli.main", "run", str(long_stream), "--estimator",
                             "fls", "--out", str(out), "--no-progress"], stderr=subprocess.DEVNULL)  # fmt: skip
    try:
        assert _wait_for(_partial_with_frames(tmp_path, "run", 5))
    finally:
        proc.kill()
        proc.wait()
    assert _snapshot(out) == before
    assert any(p.name.startswith(".run.partial-") for p in tmp_path.iterdir())  # what the kill left ...
    left = {p.name for p in tmp_path.iterdir() if p.name.startswith(".run.partial-")}
    with RunFolderTransaction(out, RUN_FILES) as tx:  # ... the next writer removes
        assert not left & set(_hidden_siblings(out)) and tx.path.name.startswith(".run.partial-")
    assert _hidden_siblings(out) == [] and _snapshot(out) == before


WORKERS_SCRIPT = textwrap.dedent("""
    import os, sys, time
    from pathlib import Path
    from slamlens.experiments.run_spec import RunSpec
    from slamlens.experiments.runner import run_all

    def slow(spec, run_dir):
        (Path(sys.argv[1]) / f"{os.getpid()}.pid").write_text("")
        time.sleep(120)

    if __name__ == "__main__":
        import signal
        from slamlens.cli.main import _raise_terminated
        signal.signal(signal.SIGTERM, _raise_terminated)
        specs = [RunSpec(estimator="x", input="y", seed=k) for k in range(2)]
        run_all(specs, slow, Path(sys.argv[1]) / "runs", backend="processes", jobs=2, progress=False)
""")


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as f:  # a zombie has exited
        return f.read().split(")")[-1].split()[0] != "Z"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
@pytest.mark.parametrize("how", ["kill", "term"])
def test_reproduce_workers_die_with_their_parent(tmp_path, how):
    script = tmp_path / "workers.py"
    script.write_text(WORKERS_SCRIPT)
    parent = subprocess.Popen([sys.executable, str(script), str(tmp_path)], stderr=subprocess.DEVNULL)
    try:
        assert _wait_for(lambda: len(list(tmp_path.glob("*.pid"))) == 2), "the workers did not start"
        pids = [int(p.stem) for p in tmp_path.glob("*.pid")]
        parent.send_signal(signal.SIGKILL if how == "kill" else signal.SIGTERM)
        parent.wait(timeout=30)
        assert _wait_for(lambda: not any(_alive(pid) for pid in pids), timeout=20), "workers outlived the parent"
    finally:
        parent.kill()
    if how == "term":
        assert parent.returncode != 0


def test_run_json_records_interrupted(tmp_path):
    with RunFolderWriter(tmp_path / "run", "fls", "traditional_global") as w:
        w.append(*_frame(0))
        w.finish(RunInfo(estimator="fls", status="interrupted", message="terminated (SIGTERM) after 1 frames"))
    info = json.loads((tmp_path / "run" / "run.json").read_text())
    assert info["status"] == "interrupted"
    assert len(read_run_output(tmp_path / "run").states) == 1
