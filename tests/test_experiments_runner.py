"""The experiment runner: parallel runs with a real (small) job, caching and resume, crashes, and Dask."""

import json

import pytest
from eval_samples import perturbed, smooth_trajectory, states_of

from slamlens.eval import absolute_trajectory_error
from slamlens.io.run_output import RunInfo, write_run_output
from slamlens.eval.inputs import load_reference, load_trajectory
from slamlens.experiments.run_spec import RunSpec, seeded_specs
from slamlens.experiments.runner import DONE_FILE, ERROR_FILE, failed, run_all
from slamlens.version import git_commit


def ate_job(spec, run_dir):
    """A real, small run: a noisy estimate of a generated flight written as a run folder, then its ATE."""
    if spec.settings.get("poison") and (run_dir.parent.parent.parent / "poison").exists():
        raise RuntimeError("poisoned run")
    truth = smooth_trajectory(n=200, seed=int(spec.input[-1]))
    est = perturbed(truth, seed=spec.seed, sigma_p=spec.settings["sigma_p"])
    write_run_output(run_dir, RunInfo(estimator=spec.estimator, settings=spec.settings, input=spec.input,
                                      seed=spec.seed), states_of(est), groundtruth=truth)  # fmt: skip
    ate = absolute_trajectory_error(load_reference(None, run_dir), load_trajectory(run_dir))
    return {"ate_m": ate.translation_rmse_m}


def expected_ate(spec):
    truth = smooth_trajectory(n=200, seed=int(spec.input[-1]))
    est = perturbed(truth, seed=spec.seed, sigma_p=spec.settings["sigma_p"])
    return absolute_trajectory_error(truth, est).translation_rmse_m


def make_specs(n, **extra):
    return [RunSpec("fake-ekf", f"sim/flight{k % 2}", seed=k, settings={"sigma_p": 0.05, **extra}) for k in range(n)]


def check_results(records, specs):
    assert [r.spec for r in records] == specs
    for record in records:
        # Written to text with 9 decimals and read back: equal to the in-memory ATE to 1e-8 m.
        assert record.result["ate_m"] == pytest.approx(expected_ate(record.spec), abs=1e-8)
        assert json.loads((record.run_dir / DONE_FILE).read_text())["key"] == record.spec.key()


@pytest.mark.parametrize("backend,jobs", [("serial", None), ("processes", 2)])
def test_runs_in_parallel_and_caches(tmp_path, backend, jobs):
    specs = make_specs(4)
    records = run_all(specs, ate_job, tmp_path, backend=backend, jobs=jobs, progress=False)
    assert [r.status for r in records] == ["done"] * 4
    check_results(records, specs)
    again = run_all(specs, ate_job, tmp_path, backend=backend, jobs=jobs, progress=False)
    assert [r.status for r in again] == ["cached"] * 4
    assert [r.result for r in again] == [r.result for r in records]


def test_interrupted_and_crashed_runs_resume(tmp_path):
    specs = make_specs(3, poison=True)
    (tmp_path / "poison").touch()
    records = run_all(specs, ate_job, tmp_path, backend="serial", progress=False)
    assert [r.status for r in records] == ["error"] * 3 and len(failed(records)) == 3
    assert "poisoned run" in (records[0].run_dir / ERROR_FILE).read_text()
    (tmp_path / "poison").unlink()
    first = run_all(specs[:1], ate_job, tmp_path, backend="serial", progress=False)
    # Interrupt the second run half-way: a partial folder without its done marker.
    partial = specs[1]
    (tmp_path / partial.folder()).mkdir(parents=True, exist_ok=True)
    (tmp_path / partial.folder() / "states.csv").write_text("half a file")
    resumed = run_all(specs, ate_job, tmp_path, backend="serial", progress=False)
    assert [r.status for r in resumed] == ["cached", "done", "done"]
    assert resumed[0].result == first[0].result
    assert not (resumed[1].run_dir / ERROR_FILE).exists()  # the folder was emptied before the rerun
    check_results(resumed, specs)


def test_a_rejected_cached_run_runs_again(tmp_path):
    specs = make_specs(3)
    first = run_all(specs, ate_job, tmp_path, backend="serial", progress=False)
    stale = first[1].run_dir
    again = run_all(specs, ate_job, tmp_path, backend="serial", progress=False,
                    is_current=lambda spec, run_dir: run_dir != stale)  # fmt: skip
    assert [r.status for r in again] == ["cached", "done", "cached"]
    check_results(again, specs)


def test_runs_record_the_commit_that_made_them(tmp_path):
    """A table built from cached runs can say which code made each: the done marker and run.json record it."""
    specs = make_specs(3)
    first = run_all(specs, ate_job, tmp_path, backend="processes", jobs=2, progress=False)
    assert [r.commit for r in first] == [git_commit()] * 3  # the workers run from the same checkout
    assert json.loads((first[0].run_dir / "run.json").read_text())["slamlens_git"] == git_commit()
    # An older run: another commit in its marker, and one from before commits were recorded.
    for record, commit in zip(first[:2], ["0ld0ne1", None]):
        marker = json.loads((record.run_dir / DONE_FILE).read_text())
        marker.pop("git")
        if commit:
            marker["git"] = commit
        (record.run_dir / DONE_FILE).write_text(json.dumps(marker))
    again = run_all(specs, ate_job, tmp_path, backend="serial", progress=False)
    assert [r.status for r in again] == ["cached"] * 3
    assert [r.commit for r in again] == ["0ld0ne1", None, git_commit()]


def test_preset_runs_are_current_only_with_todays_settings(tmp_path):
    """run_is_current compares the settings a run recorded in run.json with what its preset resolves to now."""
    from slamlens.estimators.presets import resolve
    from slamlens.experiments.estimators import peer, preset, run_is_current

    spec = preset("FLS", "fls", "fej=true").spec("sim/torus", 0)
    run_dir = tmp_path / "run"
    run_dir.mkdir()

    def record(settings, drop=(), **changes):
        recorded = {k: v for k, v in {**settings.to_dict(), **changes}.items() if k not in drop}
        (run_dir / "run.json").write_text(json.dumps({"settings": recorded}))
        return run_is_current(spec, run_dir)

    assert not run_is_current(spec, run_dir)  # no run.json: nothing says what it ran
    now = resolve("fls", ["fej=true"])
    assert record(now)
    assert not record(now, fej=False)  # e.g. the preset's default changed since
    assert not record(now, horizon_s=2.0)
    assert record(now, stereo=False, pixel_sigma=1.0)  # what the stream decided: a mono stream, its pixel sigma
    assert record(now, drop=["imu_error"])  # a setting added later did its default before it existed...
    assert not record(now, drop=["imu_integration"])  # ...unless it changed behaviour: those runs were euler
    assert run_is_current(peer("iSAM2", "gtsam-isam2").spec("sim/torus", 0), run_dir)  # peers: not compared


def test_spec_identity():
    a = RunSpec("ekf", "data/V1_01_easy", seed=3, settings={"n": 5})
    assert a.key() == RunSpec("ekf", "data/V1_01_easy", seed=3, settings={"n": 5}).key()
    assert a.key() != RunSpec("ekf", "data/V1_01_easy", seed=3, settings={"n": 6}).key()
    assert str(a.folder()).startswith("ekf/V1_01_easy/seed0003-")
    assert RunSpec.from_dict(a.to_dict()) == a
    specs = seeded_specs("ekf", "sim/torus", 3, {"n": 5}, first_seed=10)
    assert [s.seed for s in specs] == [10, 11, 12] and len({s.folder() for s in specs}) == 3
    with pytest.raises(ValueError, match="identical"):
        run_all([a, a], ate_job, "unused", progress=False)


def test_rendered_stream_key_follows_the_front_end_defaults(monkeypatch):
    """A rendered stream is the front end's output: a changed front-end default must not reuse an old stream."""
    from functools import partial

    from slamlens.experiments.streams import render_spec
    from slamlens.frontend import settings

    def key(tracker="klt"):
        return render_spec("gt/V1_01_easy.csv", 0, tracker, duration=10.0).key()

    before = key()
    assert key() == before and key("brisk") != before
    with monkeypatch.context() as patch:
        patch.setattr(settings, "FrontendSettings", partial(settings.FrontendSettings, klt_window=15))
        assert key() != before
    with monkeypatch.context() as patch:
        patch.setattr(settings, "FRONTEND_VERSION", settings.FRONTEND_VERSION + 1)
        assert key() != before
    assert key() == before


def test_dask_local_cluster(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    specs = make_specs(3)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            records = run_all(specs, ate_job, tmp_path, backend="dask", client=client, progress=False)
        assert [r.status for r in records] == ["done"] * 3
        check_results(records, specs)
        # A second reproduction through the cluster's address reruns only the run whose marker is gone.
        (records[1].run_dir / DONE_FILE).unlink()
        again = run_all(specs, ate_job, tmp_path, backend="dask", scheduler=cluster.scheduler_address, progress=False)
        assert [r.status for r in again] == ["cached", "done", "cached"]
        check_results(again, specs)
