"""TUM trajectories read and written exactly as evo does (evo is the reference implementation)."""

import numpy as np
import pytest

from slamlens.io.errors import InputFileError
from slamlens.io.tum import Trajectory, read_tum, write_tum

file_interface = pytest.importorskip("evo.tools.file_interface")


def random_trajectory(n=50, seed=0):
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return Trajectory(t=1403715274.302 + np.arange(n) * 0.005, p=rng.normal(size=(n, 3)) * 3, q_wxyz=q)


def test_evo_reads_what_we_write(tmp_path):
    traj = random_trajectory()
    write_tum(tmp_path / "a.txt", traj, header="ours")
    theirs = file_interface.read_tum_trajectory_file(str(tmp_path / "a.txt"))
    np.testing.assert_allclose(theirs.timestamps, traj.t, atol=1e-9, rtol=0)
    np.testing.assert_allclose(theirs.positions_xyz, traj.p, atol=1e-9)
    np.testing.assert_allclose(theirs.orientations_quat_wxyz, traj.q_wxyz, atol=1e-9)  # evo is (w,x,y,z) inside


def test_we_read_what_evo_writes(tmp_path):
    from evo.core.trajectory import PoseTrajectory3D

    traj = random_trajectory(seed=1)
    file_interface.write_tum_trajectory_file(str(tmp_path / "b.txt"),
                                             PoseTrajectory3D(traj.p, traj.q_wxyz, traj.t))  # fmt: skip
    ours = read_tum(tmp_path / "b.txt")
    np.testing.assert_allclose(ours.t, traj.t, atol=1e-6, rtol=0)
    np.testing.assert_allclose(ours.p, traj.p, atol=1e-6)
    np.testing.assert_allclose(ours.q_wxyz, traj.q_wxyz, atol=1e-6)


def test_shared_groundtruth_agrees_with_evo(data_dir):
    path = data_dir / "euroc" / "groundtruth" / "V1_01_easy.txt"
    ours, theirs = read_tum(path), file_interface.read_tum_trajectory_file(str(path))
    np.testing.assert_array_equal(ours.t, theirs.timestamps)
    np.testing.assert_array_equal(ours.p, theirs.positions_xyz)
    # Some rows of the file are off unit norm by 1.5e-5 (six decimals); we renormalize, evo keeps them as read.
    q = theirs.orientations_quat_wxyz
    np.testing.assert_allclose(ours.q_wxyz, q / np.linalg.norm(q, axis=1, keepdims=True), atol=1e-12)


def test_udel_gore_extra_columns_are_ignored(data_dir):
    ours = read_tum(data_dir / "trajectories" / "udel_gore.txt")
    assert ours.p.shape[1] == 3 and len(ours) > 3000


@pytest.mark.parametrize("line, message", [
    ("1.0 2 3 4 0 0 0\n", r"t.txt:2: expected 8 columns"),
    ("1.0 2 3 x 0 0 0 1\n", r"t.txt:2: not a number"),
    ("1.0 2 3 nan 0 0 0 1\n", r"t.txt:2: NaN"),
    ("0.5 2 3 4 0 0 0 1\n", r"t.txt:2: timestamp 0.5 does not increase"),
    ("1.0 2 3 4 0 0 0 2\n", r"t.txt:2: quaternion norm"),
])  # fmt: skip
def test_malformed_tum(tmp_path, line, message):
    (tmp_path / "t.txt").write_text("0.5 0 0 0 0 0 0 1\n" + line)
    with pytest.raises(InputFileError, match=message):
        read_tum(tmp_path / "t.txt")
