"""``--format tum|euroc|kitti``: a run's trajectory written in each format reads back in evo (its own file
readers) as the same poses, and times where the format has them."""

import numpy as np
import pytest
from evo.tools import file_interface

from slamlens import lie
from slamlens.cli.main import main
from slamlens.io.states import read_states_csv
from slamlens.io.trajectory_formats import kitti_times_path


@pytest.fixture(scope="module")
def run_folder(noisy_replay, tmp_path_factory):
    out = tmp_path_factory.mktemp("formats") / "run"
    assert main(["run", str(noisy_replay), "--estimator", "msckf", "--out", str(out), "--no-progress",
                 "--format", "kitti"]) == 0  # fmt: skip
    return out


def _rotations(q_wxyz):
    return np.array([lie.quat_to_rot(q) for q in q_wxyz])


@pytest.mark.parametrize("fmt", ["tum", "euroc", "kitti"])
def test_evo_reads_every_format_as_the_runs_poses(fmt, run_folder, tmp_path, capsys):
    states = read_states_csv(run_folder / "states.csv")
    out = tmp_path / f"trajectory.{fmt}"
    assert main(["export", str(run_folder), "--format", fmt, "--out", str(out)]) == 0
    if fmt == "tum":
        traj = file_interface.read_tum_trajectory_file(str(out))
    elif fmt == "euroc":
        traj = file_interface.read_euroc_csv_trajectory(str(out))
    else:
        traj = file_interface.read_kitti_poses_file(str(out))
    assert traj.num_poses == len(states)
    assert np.allclose(traj.positions_xyz, states.p, atol=1e-8)
    R = np.array([T[:3, :3] for T in traj.poses_se3])
    assert np.allclose(R, _rotations(states.q_wxyz), atol=1e-7)
    if fmt == "kitti":
        times = np.loadtxt(kitti_times_path(out))
    else:
        times = traj.timestamps
    assert np.allclose(times, states.t_ns * 1e-9, atol=1e-6, rtol=0)


def test_run_format_writes_the_extra_file_and_keeps_tum(run_folder):
    assert (run_folder / "trajectory.txt").is_file()
    kitti = file_interface.read_kitti_poses_file(str(run_folder / "trajectory_kitti.txt"))
    tum = file_interface.read_tum_trajectory_file(str(run_folder / "trajectory.txt"))
    assert np.allclose(kitti.positions_xyz, tum.positions_xyz, atol=1e-8)
    assert (run_folder / "trajectory_kitti_times.txt").is_file()


def test_unknown_format_is_refused(run_folder, tmp_path, capsys):
    with pytest.raises(SystemExit):
        main(["export", str(run_folder), "--format", "g2o", "--out", str(tmp_path / "x")])
    assert "invalid choice: 'g2o'" in capsys.readouterr().err
