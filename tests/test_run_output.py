"""The run-output folder: written atomically by one call, read back exactly, bad files named with their line."""

import json

import numpy as np
import pytest
from eval_samples import smooth_trajectory, states_of

from slamlens.datasets.paths import shared_data_dir
from slamlens.io.run_output import CovarianceSeries, RunInfo, read_run_output, write_run_output
from slamlens.io.errors import InputFileError
from slamlens.io.states import STATE_COLUMNS, NavStates, read_states_csv, seconds_to_ns, write_states_csv


@pytest.fixture
def run(tmp_path):
    rng = np.random.default_rng(0)
    states = states_of(smooth_trajectory(n=20), seed=1)
    A = rng.normal(size=(20, 15, 15))
    P = A @ A.transpose(0, 2, 1) + np.eye(15)
    cov = CovarianceSeries(states.t_ns[::2], P[::2], "right_invariant")
    truth = states_of(smooth_trajectory(n=20), seed=2)
    info = RunInfo(estimator="ri-fls", settings={"horizon_s": 1.0}, input="stream/", seed=3, t0_ns=int(states.t_ns[0]))
    write_run_output(tmp_path / "run", info, states, cov, {"frames": 20, "total_seconds": 0.5}, truth)
    return tmp_path / "run", states, cov, truth


def test_round_trip(run):
    folder, states, cov, truth = run
    out = read_run_output(folder)
    np.testing.assert_array_equal(out.states.t_ns, states.t_ns)
    for name in ("p", "q_wxyz", "v", "b_g", "b_a"):
        np.testing.assert_allclose(getattr(out.states, name), getattr(states, name), rtol=1e-11, atol=1e-13)
        np.testing.assert_allclose(getattr(out.groundtruth, name), getattr(truth, name), rtol=1e-11, atol=1e-13)
    np.testing.assert_array_equal(out.covariance.covariance, cov.covariance)
    np.testing.assert_array_equal(out.covariance.t_ns, cov.t_ns)
    assert out.covariance.chart == "right_invariant"
    assert out.info["estimator"] == "ri-fls" and out.info["seed"] == 3 and out.info["settings"] == {"horizon_s": 1.0}
    assert out.timing == {"frames": 20, "total_seconds": 0.5}
    np.testing.assert_allclose(out.trajectory.t, states.t, atol=1e-6)  # TUM seconds: 9 decimals of ~1.4e9 s
    np.testing.assert_allclose(out.trajectory.p, states.p, atol=1e-9)
    assert not list(folder.glob(".*.tmp"))  # atomic writes leave no temporary files


def test_rewrite_removes_stale_files(run):
    folder, states, _, _ = run
    write_run_output(folder, RunInfo(estimator="ekf"), states)
    out = read_run_output(folder)
    assert out.covariance is None and out.groundtruth is None
    assert not (folder / "covariance.npz").exists() and not (folder / "groundtruth_states.csv").exists()


def test_groundtruth_of_a_stream_is_accepted_as_is(tmp_path):
    """A stream's ground truth (NavStates, as Stream.groundtruth_states returns) goes in directly: full states as
    groundtruth_states.csv, poses-only states (EuRoC TUM ground truth) as groundtruth.txt."""
    states = states_of(smooth_trajectory(n=10), seed=1)
    gt_file = tmp_path / "gt.csv"
    write_states_csv(gt_file, states)
    stream_truth = read_states_csv(gt_file)  # what Stream.groundtruth_states does
    write_run_output(tmp_path / "full", RunInfo(estimator="x"), states, groundtruth=stream_truth)
    out = read_run_output(tmp_path / "full")
    assert out.info["groundtruth"] == "groundtruth_states.csv"
    np.testing.assert_array_equal(out.groundtruth.t_ns, states.t_ns)
    np.testing.assert_allclose(out.groundtruth.b_a, states.b_a, rtol=1e-11, atol=1e-13)
    poses_only = NavStates(states.t_ns, states.p, states.q_wxyz)
    write_run_output(tmp_path / "poses", RunInfo(estimator="x"), states, groundtruth=poses_only)
    out = read_run_output(tmp_path / "poses")
    assert out.info["groundtruth"] == "groundtruth.txt" and not (tmp_path / "poses" / "groundtruth_states.csv").exists()
    np.testing.assert_allclose(out.groundtruth.t, states.t, atol=1e-6)  # TUM seconds: 9 decimals of ~1.4e9 s
    np.testing.assert_allclose(out.groundtruth.p, states.p, atol=1e-9)


def test_states_writer_refuses_missing_velocity_and_bad_quaternions(tmp_path):
    states = states_of(smooth_trajectory(n=5))
    with pytest.raises(ValueError, match="needs velocity and biases"):
        write_states_csv(tmp_path / "a.csv", NavStates(states.t_ns, states.p, states.q_wxyz))
    states.q_wxyz[3] *= 1.01
    with pytest.raises(ValueError, match="quaternion 3 is not unit"):
        write_states_csv(tmp_path / "b.csv", states)
    assert not (tmp_path / "b.csv").exists()


def test_seconds_to_ns_is_exact_on_large_clocks():
    np.testing.assert_array_equal(seconds_to_ns([0.0, 0.05, 1.000000001], t0_ns=1_403_715_273_262_142_976),
                                  [1_403_715_273_262_142_976, 1_403_715_273_312_142_976, 1_403_715_274_262_142_977])


def test_bad_states_line_is_named(run):
    folder = run[0]
    lines = (folder / "states.csv").read_text().splitlines()
    lines[4] = lines[4].replace(",", ";", 1)
    (folder / "states.csv").write_text("\n".join(lines) + "\n")
    with pytest.raises(InputFileError, match=r"states\.csv:5: expected 17 fields"):
        read_run_output(folder)


def test_non_increasing_timestamp_is_named(tmp_path):
    path = tmp_path / "s.csv"
    row = ",0,0,0,1,0,0,0,0,0,0,0,0,0,0,0,0"
    header = "#" + ",".join(c.name for c in STATE_COLUMNS)
    path.write_text(f"{header}\n100{row}\n200{row}\n200{row}\n")
    with pytest.raises(InputFileError, match=r"s\.csv:4: column 't_ns' repeats the previous row \(200 after 200\)"):
        read_states_csv(path)


def test_bad_json_line_is_named(run):
    folder = run[0]
    (folder / "timing.json").write_text('{\n "frames": 20,\n "total": ,\n}\n')
    with pytest.raises(InputFileError, match=r"timing\.json:3: invalid JSON"):
        read_run_output(folder)


def test_incomplete_folder_and_bad_fields(run, tmp_path):
    folder = run[0]
    info = json.loads((folder / "run.json").read_text())
    info["covariance_chart"] = "left_handed"
    (folder / "run.json").write_text(json.dumps(info))
    with pytest.raises(InputFileError, match="covariance_chart"):
        read_run_output(folder)
    (folder / "run.json").unlink()
    with pytest.raises(InputFileError, match="run.json' is missing"):
        read_run_output(folder)


def test_bad_covariance_is_rejected(run):
    folder = run[0]
    with np.load(folder / "covariance.npz") as data:
        P, t = data["covariance"].copy(), data["t"]
    P[2, 0, 1] += 1.0  # no longer symmetric
    np.savez(folder / "covariance.npz", covariance=P, t=t)
    with pytest.raises(InputFileError, match=r"covariance\.npz: frame 2 is not symmetric"):
        read_run_output(folder)
    np.savez(folder / "covariance.npz", covariance=P, t=t * 1e-9)
    with pytest.raises(InputFileError, match="int64 nanoseconds"):
        read_run_output(folder)


def test_writer_refuses_nan_and_missing_states(tmp_path):
    states = states_of(smooth_trajectory(n=5))
    states.p[2, 1] = np.nan
    with pytest.raises(ValueError, match="'p' holds NaN"):
        write_run_output(tmp_path / "a", RunInfo(estimator="x"), states)
    with pytest.raises(ValueError, match="must have states"):
        write_run_output(tmp_path / "b", RunInfo(estimator="x"))
    with pytest.raises(ValueError, match="NaN or infinite"):
        write_run_output(tmp_path / "c", RunInfo(estimator="x", status="failed"), timing={"t": float("nan")})


def test_reads_euroc_ground_truth_states():
    data = shared_data_dir(required=False)
    path = data / "euroc/groundtruth/V1_01_easy_20hz_states.csv" if data else None
    if path is None or not path.is_file():
        pytest.skip("shared EuRoC ground truth not available")
    states = read_states_csv(path, asl=True)
    assert states.t_ns[0] == 1403715273262142976
    np.testing.assert_allclose(states.q_wxyz[0], np.array([0.069433, -0.824237, -0.106942, -0.551702]) /
                               np.linalg.norm([0.069433, -0.824237, -0.106942, -0.551702]))  # fmt: skip


@pytest.mark.parametrize("kind", ["poses", "positions"])
def test_a_run_carries_a_streams_ground_truth_without_states(noisy_replay, tmp_path, kind):
    """A stream with poses only (groundtruth.txt) or positions only (groundtruth_positions.csv) gives its run
    folder that ground truth, on the input clock, not nothing."""
    import shutil

    from slamlens.estimators.runner import run_stream
    from slamlens.io.states import write_position_csv
    from slamlens.io.stream import Stream

    stream = tmp_path / "stream"
    shutil.copytree(noisy_replay, stream)
    truth = Stream.open(stream).groundtruth_states
    (stream / "groundtruth_states.csv").unlink()
    if kind == "positions":
        (stream / "groundtruth.txt").unlink()
        write_position_csv(stream / "groundtruth_positions.csv", NavStates(truth.t_ns, truth.p, None))
    run_stream(stream, tmp_path / "run", "msckf", progress=False, max_frames=5)
    out = read_run_output(tmp_path / "run")
    name = {"poses": "groundtruth.txt", "positions": "groundtruth_positions.csv"}[kind]
    assert out.info["groundtruth"] == name
    carried = out.groundtruth
    t_ns = seconds_to_ns(carried.t) if kind == "poses" else carried.t_ns
    assert np.abs(t_ns - truth.t_ns).max() <= 1000 and np.allclose(carried.p, truth.p, atol=1e-9)
    assert (carried.q_wxyz is None) == (kind == "positions")
